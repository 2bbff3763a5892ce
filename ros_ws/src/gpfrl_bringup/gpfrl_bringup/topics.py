"""What the recorder and the live view share about the graph's topics: which ones to take and
the QoS that receives what their publishers send.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def hidden(topic: str) -> bool:
    """A hidden topic: one of its name's parts starts with ``_`` (``/_action/...``)."""
    return any(part.startswith("_") for part in topic.split("/"))


def selected(topic: str, wanted: Collection[str], excluded: Collection[str],
             include_hidden: bool = False) -> bool:  # fmt: skip
    """Whether to take ``topic``: never an excluded one; only a wanted one when some are
    named; else every topic but the hidden ones (unless ``include_hidden``)."""
    if topic in excluded:
        return False
    if wanted:
        return topic in wanted
    return include_hidden or not hidden(topic)


def matching_qos(offered: Sequence[Any], depth: int) -> QoSProfile:
    """A subscription's QoS that matches every publisher's offered profile: reliable only if
    they all are, transient-local (latched: a late subscriber gets the last messages) only if
    they all are; keep the last ``depth``."""
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


__all__ = ["hidden", "matching_qos", "selected"]
