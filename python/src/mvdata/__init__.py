"""mvdata's Python side: the training-shard reader (`mvdata.shards`), JPEG decoding
(`mvdata.jpeg`), a PyTorch Dataset (`mvdata.torch`, with the `torch` extra) and the policy
protocol of `mvcollect evaluate --policy` (`mvdata.policy`; importing it hands stdout to the
protocol, so this package does not import it for you)."""
from mvdata.arrays import decode_array, encode_array
from mvdata.shards import ShardDataset, decode_sample

__version__ = "0.1.0"
__all__ = ["ShardDataset", "decode_array", "decode_sample", "encode_array", "__version__"]
