"""The Qt-free sequence document, its undoable commands and the playback clock (fake clock, no sleeps)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from codec.faps import fap
from editor.sequence.model import DeleteKeys, MoveKeys, RecordKey, SequenceDocument, SetInterp, SetKeyValue
from editor.sequence.playback import PlaybackClock
from muscles.keyframes import KeyframeError, KeyTrack

JAW = fap("open_jaw").index


def pose(jaw: int) -> np.ndarray:
    v = np.zeros(68, np.int64)
    v[JAW] = jaw
    return v


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_record_undo_redo_and_cache():
    doc = SequenceDocument(KeyTrack(20))
    fired = []
    doc.changed.connect(lambda: fired.append(1))
    a = RecordKey(doc, 0, pose(0))
    a.redo()
    b = RecordKey(doc, 10, pose(400))
    b.redo()
    assert doc.frame(5)[0][JAW] == 200
    b.undo()
    assert doc.frame(5)[0][JAW] == 0
    assert 10 not in doc.track
    b.redo()
    assert doc.frame(5)[0][JAW] == 200
    assert len(fired) == 4


def test_rerecording_a_key_undoes_to_the_old_key():
    doc = SequenceDocument(KeyTrack(20))
    RecordKey(doc, 4, pose(100)).redo()
    c = RecordKey(doc, 4, pose(-50))
    c.redo()
    assert doc.track[4].values[JAW] == -50
    c.undo()
    assert doc.track[4].values[JAW] == 100


def test_move_selected_keys_undo_and_refusal_up_front():
    doc = SequenceDocument(KeyTrack(50))
    for f in (0, 10, 20, 30):
        RecordKey(doc, f, pose(f)).redo()
    doc.select_keys([10, 20])
    m = MoveKeys(doc, doc.selected_keys, 5)
    m.redo()
    assert doc.track.frames == [0, 15, 25, 30]
    assert doc.selected_keys == {15, 25}
    m.undo()
    assert doc.track.frames == [0, 10, 20, 30]
    with pytest.raises(KeyframeError, match="land on the key at frame 30"):
        MoveKeys(doc, [20], 10)


def test_delete_interp_and_curve_value_commands_undo():
    doc = SequenceDocument(KeyTrack(20))
    RecordKey(doc, 0, pose(0)).redo()
    RecordKey(doc, 10, pose(1000)).redo()
    s = SetInterp(doc, [0], "smooth")
    s.redo()
    assert doc.frame(2)[0][JAW] < 200
    s.undo()
    assert doc.frame(2)[0][JAW] == 200
    v = SetKeyValue(doc, 10, 3, 600, drag=1)
    v.redo()
    assert doc.frame(5)[0][JAW] == 300
    nxt = SetKeyValue(doc, 10, 3, 800, drag=1)
    assert v.can_merge(nxt) and not v.can_merge(SetKeyValue(doc, 10, 3, 1, drag=2))
    v.undo()
    assert doc.frame(5)[0][JAW] == 500
    d = DeleteKeys(doc, [0, 10])
    d.redo()
    assert len(doc.track) == 0
    d.undo()
    assert doc.track.frames == [0, 10]


def test_document_dict_round_trip():
    doc = SequenceDocument(KeyTrack(20, fps=30))
    RecordKey(doc, 3, pose(77)).redo()
    doc.select_faps([3, 31])
    doc.set_playhead(7)
    back = SequenceDocument.from_dict(json.loads(json.dumps(doc.to_dict())))
    assert back.sequence().equals(doc.sequence())
    assert back.selected_faps == [3, 31] and back.playhead == 7 and back.fps == 30
    with pytest.raises(KeyframeError, match="format: must be 'fba-studio.sequence'"):
        SequenceDocument.from_dict({"schema": "nope"})


def test_clock_advances_at_the_frame_rate():
    clock = FakeClock()
    c = PlaybackClock(25, 100, now=clock)
    c.start(0)
    frames = []
    for _ in range(50):
        clock.t += 0.02  # ticks twice per frame period
        t = c.tick()
        if t.changed:
            frames.append(t.frame)
    assert frames == list(range(1, 26))  # 1 s at 25 fps: every frame, none dropped
    assert c.dropped == 0


def test_clock_drops_frames_rather_than_drifting():
    clock = FakeClock()
    c = PlaybackClock(25, 1000, now=clock)
    c.start(10)
    shown = []
    for _ in range(10):
        clock.t += 0.1  # rendering takes 100 ms a frame: 2.5 frame periods
        shown.append(c.tick())
    assert shown[-1].frame == 10 + 25  # after 1 s the playhead is 25 frames on: no drift
    assert sum(t.dropped for t in shown) == 25 - 10  # 10 shown, 15 dropped
    assert c.dropped == 15
    assert c.achieved_fps() == pytest.approx(11 / 1.0)


def test_clock_stops_at_the_end_or_loops():
    clock = FakeClock()
    c = PlaybackClock(10, 5, now=clock)
    c.start(0)
    clock.t += 0.75
    t = c.tick()
    assert t.finished and t.frame == 4 and not c.playing
    c.start(4)  # at the end: play starts over
    assert c.tick().frame == 0
    c = PlaybackClock(10, 5, now=clock, loop=True)
    c.start(3)
    clock.t += 0.3
    t = c.tick()
    assert t.frame == 1 and not t.finished and t.dropped == 2


def test_opening_picks_the_most_moving_faps_for_the_curves():
    t = KeyTrack(20)
    t.record(0, pose(0))
    v = pose(900)
    v[30] = 40  # FAP 31 moves a little
    v[40] = -300  # FAP 41 moves more
    t.record(10, v)
    doc = SequenceDocument()
    doc.replace(t)
    assert doc.selected_faps == [3, 31, 41]
    doc.select_faps([5])
    doc.replace(t.copy())
    assert doc.selected_faps == [5]  # a choice the user made is kept


def test_a_new_fap_on_one_key_leaves_the_others_and_undo_restores_the_masks():
    doc = SequenceDocument(KeyTrack(20))
    RecordKey(doc, 0, pose(100)).redo()
    RecordKey(doc, 10, pose(100)).redo()
    before = doc.sequence().copy()
    v = SetKeyValue(doc, 10, 31, 90)  # FAP 31 was sent by no key
    v.redo()
    seq = doc.sequence()
    assert seq.values[0, 30] == 0 and seq.values[10, 30] == 90 and seq.values[5, 30] == 45
    v.undo()
    assert doc.sequence().equals(before)  # masks too, not only the values shown
    vals = pose(0)  # a recorded pose at 15: jaw back to 0, and the brow, sent by no key so far
    vals[30] = 50
    r = RecordKey(doc, 15, vals)
    r.redo()
    assert doc.frame(10)[0][30] == 0 and doc.frame(15)[0][30] == 50
    r.undo()
    assert doc.sequence().equals(before)
