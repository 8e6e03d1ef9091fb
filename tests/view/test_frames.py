"""Which snapshots become the page's frames (``eventswarm/view/frames.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from eventswarm.view.frames import frame_indices


@pytest.mark.parametrize(
    ("count", "most"), [(1, 2), (5, 5), (6, 5), (401, 500), (401, 50), (1000, 7)]
)
def test_frame_indices_keep_the_ends_and_at_most_max_frames(count, most):
    idx = frame_indices(count, most)
    assert idx[0] == 0 and idx[-1] == count - 1
    assert len(idx) <= most and np.all(np.diff(idx) > 0)
    if count <= most:
        assert len(idx) == count
