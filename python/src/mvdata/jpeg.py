"""JPEG decoding for the camera field `rgb_jpeg`, with the fastest decoder installed:
libjpeg-turbo through simplejpeg (`pip install './python[jpeg]'`), else Pillow."""
import io
from typing import Any, Callable, Optional, Tuple

import numpy as np
import numpy.typing as npt

Decoder = Callable[[bytes], npt.NDArray[np.uint8]]


def _simplejpeg() -> Decoder:
    import simplejpeg

    def decode(data: bytes) -> npt.NDArray[np.uint8]:
        out: npt.NDArray[np.uint8] = simplejpeg.decode_jpeg(data, colorspace="RGB")
        return out

    return decode


def _pillow() -> Decoder:
    from PIL import Image  # type: ignore[import-untyped,unused-ignore]  # Debian's Pillow 9 has no py.typed

    def decode(data: bytes) -> npt.NDArray[np.uint8]:
        image: Any = Image.open(io.BytesIO(data))
        if image.mode != "RGB":
            image = image.convert("RGB")
        return np.asarray(image)

    return decode


DECODERS = {"simplejpeg": _simplejpeg, "pillow": _pillow}


def _fastest() -> Tuple[str, Decoder]:
    """The first decoder of `DECODERS` that is installed, with its name."""
    for name, make in DECODERS.items():
        try:
            return name, make()
        except ImportError:
            continue
    raise ImportError("no JPEG decoder: install simplejpeg (pip install 'mvdata[jpeg]') or Pillow")


def decoder(name: str = "auto") -> Decoder:
    """The decoder `name` (simplejpeg, pillow), or with `auto` the fastest one installed."""
    if name == "auto":
        return _fastest()[1]
    if name not in DECODERS:
        raise ValueError(f"unknown JPEG decoder {name!r} (have {sorted(DECODERS)})")
    return DECODERS[name]()


def decoder_name() -> str:
    """The name of the decoder `decoder()` picks ("none" when none is installed)."""
    try:
        return _fastest()[0]
    except ImportError:
        return "none"


_auto: Optional[Decoder] = None


def decode_jpeg(data: bytes) -> npt.NDArray[np.uint8]:
    """A JPEG as uint8 RGB [H, W, 3], with the fastest decoder installed."""
    global _auto
    if _auto is None:
        _auto = decoder()
    return _auto(data)
