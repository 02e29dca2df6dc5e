"""muscles: the face rig and the displacement-controlling muscle model (numpy/scipy, no Qt)."""
