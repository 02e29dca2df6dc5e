"""Where things are on the default head: landmark positions and part sizes, in millimetres, standard axes.

One place for every number the generator uses, so the proportions can be checked against
../shared/design/FACE.md (Farkas' adult averages: pupils 62 mm apart, mouth 53 mm wide, nasion-subnasale
about 50 mm, subnasale-stomion about 28 mm, head 225 x 150 x 190 mm). Paired features are given for the
face's left side (+x) and mirrored.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Layout:
    # --- ray origin for sampling the implicit surface (inside the head, behind the face)
    origin: tuple = (0.0, -10.0, 20.0)
    origin_mid: tuple = (0.0, -22.0, 50.0)  # for rays through the eyes and the nose
    origin_low: tuple = (0.0, -84.0, 24.0)  # for rays below the nose (see facegen_grid.ray_origin)
    # --- big masses
    cranium_c: tuple = (0.0, 28.0, -6.0)
    cranium_r: tuple = (74.0, 80.0, 96.0)
    midface_c: tuple = (0.0, -20.0, 30.0)
    midface_r: tuple = (62.0, 40.0, 58.0)
    jaw_c: tuple = (0.0, -70.0, 25.0)
    jaw_r: tuple = (52.0, 44.0, 64.0)
    cheekbone_c: tuple = (46.0, -14.0, 56.0)
    cheekbone_r: tuple = (18.0, 11.0, 16.0)
    cheek_c: tuple = (38.0, -46.0, 44.0)
    cheek_r: tuple = (26.0, 30.0, 30.0)
    brow_c: tuple = (0.0, 15.0, 84.0)
    brow_r: tuple = (50.0, 9.0, 12.0)
    muzzle_c: tuple = (0.0, -61.0, 74.0)
    muzzle_r: tuple = (38.0, 24.0, 24.0)
    # the jaw line, chin to angle (mirrored), bent at mandible_m: seen from below the mandible is a U, and a
    # straight bar from chin to angle cut its front corners so deep that the chin stood out as a pad
    mandible_a: tuple = (7.0, -108.0, 75.0)
    mandible_m: tuple = (25.0, -104.0, 58.0)
    mandible_b: tuple = (44.0, -87.0, 8.0)
    mandible_r: tuple = (8.0, 9.5)  # radius at the chin end, at the angle
    mandible_blend: float = 20.0
    chin_a: tuple = (0.0, -104.0, 77.0)  # the chin's front: a short bar across (mirrored), not a ball
    chin_b: tuple = (11.0, -105.0, 74.0)
    chin_r: tuple = (12.0, 11.0)
    chin_blend: float = 26.0
    neck_c: tuple = (0.0, 0.0, -9.0)
    neck_r: tuple = (45.0, 53.0)
    neck_bottom: float = -215.0
    neck_top: float = 25.0
    neck_lean_from: float = -115.0  # below this the neck's back slopes back and its base widens
    neck_back_slope: float = 0.22  # mm back per mm down, at the back (the front stays about upright)
    neck_flare: tuple = (16.0, 4.0)  # the base widens towards the shoulders (x, z) over its last 35 mm
    scm_a: tuple = (44.0, -74.0, -30.0)  # sternocleidomastoid: mastoid, mid-neck, sternal notch (mirrored)
    scm_b: tuple = (35.0, -140.0, 10.0)
    scm_c: tuple = (11.0, -212.0, 42.0)
    scm_r: float = 7.0
    neck_blend: float = 28.0  # the under-chin into the throat: an open angle, not a right one
    # --- eyes: pupils at y = 0, 62 mm apart (ES0); eyeball 24 mm, iris 11.7 mm, pupil 1/3 of the iris
    eye_c: tuple = (31.0, 0.0, 76.0)
    eyeball_radius: float = 12.0
    iris_radius: float = 5.85
    pupil_radius: float = 1.95
    lid_radius: float = 13.0
    socket_c: tuple = (32.0, 5.5, 96.0)
    socket_r: tuple = (18.0, 11.5, 12.5)
    eye_inner_x: float = 15.5  # endocanthion (33 mm apart)
    eye_outer_x: float = 46.5  # exocanthion (93 mm apart; eye opening 31 mm wide)
    # --- nose
    nose_root: tuple = (0.0, 5.0, 88.0)
    nose_bump: tuple = (0.0, -14.0, 101.0)
    nose_lobule: tuple = (0.0, -24.0, 107.0)
    nose_body_c: tuple = (0.0, -18.0, 92.0)
    nose_body_r: tuple = (9.0, 22.0, 12.0)
    nose_base_c: tuple = (0.0, -33.0, 95.0)
    nose_base_r: tuple = (12.5, 8.0, 10.0)
    lobule_c: tuple = (0.0, -28.0, 106.0)
    lobule_r: tuple = (9.5, 8.0, 9.0)
    ala_c: tuple = (9.5, -36.0, 96.5)
    ala_r: tuple = (7.5, 5.5, 7.5)
    columella_a: tuple = (0.0, -35.0, 106.0)
    columella_b: tuple = (0.0, -44.0, 99.0)
    nostril_c: tuple = (6.5, -40.5, 102.0)
    nostril_r: tuple = (3.5, 2.6, 5.5)
    # --- mouth: stomion at y = -76 (subnasale about -48: MNS0 about 28), corners at x = +-25.5
    stomion_y: float = -76.0
    mouth_corner_x: float = 25.5
    lip_upper_c: tuple = (0.0, -71.0, 90.5)
    lip_upper_r: tuple = (24.0, 5.0, 6.0)
    lip_lower_c: tuple = (0.0, -81.5, 89.0)
    lip_lower_r: tuple = (22.0, 6.0, 6.5)
    lip_bend: float = 30.0  # radius (mm) of the arch the lips are bent around, seen from above
    vermilion_upper: float = 8.0  # height of the upper vermilion at the midline
    vermilion_lower: float = 9.5
    # --- teeth and tongue (relative to the stomion's depth, set by the generator)
    teeth_behind_lips: float = 9.0
    teeth_thickness: float = 3.0
    teeth_below_stomion: float = 2.5  # the biting edge, so that a little of the upper teeth shows when open
    teeth_height: float = 10.0
    arch_half_width: float = 20.0
    arch_depth: float = 22.0
    # --- ears (left): centre, size
    ear_c: tuple = (71.5, -9.0, -8.0)
    ear_height: float = 62.0
    ear_width: float = 33.0
    # --- brows (left): inner end, top, outer end (x, y) on the front
    brow_inner: tuple = (13.5, 15.0)
    brow_top: tuple = (33.0, 21.0)
    brow_outer: tuple = (52.0, 16.0)
    # --- head rotation and hairline
    spine_top: tuple = (0.0, -38.0, -18.0)  # 7.1, inside the head, below and behind the ear canals
    jaw_hinge: tuple = (0.0, -18.0, 0.0)  # condyles in front of the ears; the hinge axis is x
    hairline_y: float = 62.0


L = Layout()
