"""nyquist: image resampling on the GPU with free (B, C) cubics, stated
error bounds and an f64 reference.

Arrays are uint8, uint16 or float32 of shape (H, W), (H, W, C) with C from 1
to 4, or (N, H, W, C); the output has the same dtype and channels. Sizes are
keyword-only (``width=``, ``height=``, ``scale=``, ``fit=(w, h)``), and the
options, defaults and messages are those of ``nyquist resize``:

>>> import numpy as np, nyquist
>>> img = np.zeros((480, 640, 3), np.uint8)
>>> nyquist.resize(img, width=320).shape
(240, 320, 3)

Bad arguments raise ``ValueError`` (an unknown keyword ``TypeError``);
device and file failures raise ``nyquist.NyquistError`` (an ``OSError``;
a missing input is ``FileNotFoundError``). The work runs with
the GIL released, and a ``Resizer`` may be shared between threads.
"""

from ._nyquist import (
    NyquistError,
    Resizer,
    __version__,
    check_options,
    filters,
    imread,
    imwrite,
    info,
    resize,
    resize_file,
    zoneplate,
)

__all__ = [
    "NyquistError",
    "Resizer",
    "__version__",
    "check_options",
    "filters",
    "imread",
    "imwrite",
    "info",
    "resize",
    "resize_file",
    "zoneplate",
]
