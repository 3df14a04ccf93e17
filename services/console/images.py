"""The page's images: the Kinect's colour frame, or its depth in false colour, as JPEG."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

#: JPEG quality of the page's frames: 640 x 480 in about 40 kB, 4 ms (Pillow, one core)
QUALITY = 80
#: mm: the depth colour scale's ends (the Kinect reads 0.5-4 m; the table is 0.8-1.4 m
#: from the camera)
NEAR, FAR = 500, 2000


def _ramp() -> np.ndarray:
    """256 x 3 uint8: near = warm, far = cool (a blue-to-yellow ramp, no library colormap
    at run time); index 0 (no reading) black."""
    t = np.linspace(0.0, 1.0, 256)
    rgb = np.stack([0.15 + 0.85 * (1 - t), 0.2 + 0.6 * np.sin(np.pi * t) ** 0.5, 0.3 + 0.7 * t])
    lut = (255 * np.clip(rgb.T, 0, 1)).astype(np.uint8)
    lut[0] = 0
    return lut


_LUT = _ramp()


def jpeg(rgb: np.ndarray, quality: int = QUALITY) -> bytes:
    """An H x W x 3 uint8 image as JPEG bytes."""
    out = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), "RGB").save(
        out, format="JPEG", quality=quality
    )
    return out.getvalue()


def depth_colour(depth_mm: np.ndarray) -> np.ndarray:
    """uint16 mm depth -> H x W x 3 uint8: NEAR..FAR mapped onto the ramp, no reading black."""
    depth = depth_mm.astype(np.float32)
    index = 1 + (np.clip((depth - NEAR) / (FAR - NEAR), 0, 1) * 254).astype(np.uint8)
    index[depth_mm == 0] = 0
    return _LUT[index]
