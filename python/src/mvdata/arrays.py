"""The array maps of mvdata's MessagePack messages (shard samples, policy observations):
`{dtype, shape, data}` with little-endian data."""
from typing import Any, Dict

import numpy as np
import numpy.typing as npt

ArrayMap = Dict[str, Any]


def is_array(value: Any) -> bool:
    """Whether a decoded MessagePack value is an array map."""
    return isinstance(value, dict) and "dtype" in value and "data" in value


_DTYPES: Dict[str, "np.dtype[Any]"] = {}


def decode_array(a: ArrayMap) -> npt.NDArray[Any]:
    """A {dtype, shape, data} map as a numpy array (a read-only view of `data`)."""
    name = a["dtype"]
    dtype = _DTYPES.get(name)
    if dtype is None:
        dtype = _DTYPES[name] = np.dtype(name).newbyteorder("<")
    return np.frombuffer(a["data"], dtype=dtype).reshape(a["shape"])


def encode_array(a: npt.ArrayLike, dtype: str = "<f4") -> ArrayMap:
    """An array as a {dtype, shape, data} map."""
    arr = np.ascontiguousarray(a, dtype=dtype)
    return {"dtype": arr.dtype.name, "shape": list(arr.shape), "data": arr.tobytes()}


def decode_arrays(message: Dict[str, Any]) -> Dict[str, Any]:
    """A message with every array map as a numpy array, the other fields as they are."""
    return {k: decode_array(v) if is_array(v) else v for k, v in message.items()}
