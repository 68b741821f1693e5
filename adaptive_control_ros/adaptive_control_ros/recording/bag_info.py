"""What a rosbag2 directory holds, and its messages in the order and at the times they were
recorded, without rclpy (``bag_tool`` prints and plays them).

``info_text(bag)``: ``ros2 bag info``'s summary: files, size, storage, the receive-time span,
the message count, and per topic its type, count and the recorded QoS (reliability,
durability); the sim-time span of /joint_states where the bag has it.
``connections(bag, topics)``: the connections to play; ``recorded(bag, topics)``: (connection,
offset in s from the first message, raw CDR) of every message of ``topics`` (all when empty), in receive-time order.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterator, Optional, Sequence

from rosbags.rosbag2 import Reader

from msgs_schema import topics as names


def _size(path: Path) -> str:
    size = float(sum(f.stat().st_size for f in path.iterdir() if f.is_file()))
    for unit in ("B", "KiB", "MiB", "GiB"):
        if size < 1024 or unit == "GiB":
            return f"{size:.1f} {unit}"
        size /= 1024
    return ""


def _qos_text(connection) -> str:
    profiles = getattr(connection.ext, "offered_qos_profiles", None) or []
    if not profiles:
        return "no QoS recorded"
    q = profiles[0]
    return f"{q.reliability.name.lower()}, {q.durability.name.lower()}"


def _sim_span(reader: Reader) -> Optional[str]:
    from .bag_reader import read_bag

    if not any(c.topic == names.JOINT_STATES for c in reader.connections):
        return None
    t = read_bag(reader.path).joint_states().t
    return f"{t.min():.6f} .. {t.max():.6f} s ({names.JOINT_STATES} stamps)" if t.size else None


def info_text(bag: Path | str) -> str:
    """The summary of ``bag``; FileNotFoundError or ValueError naming what is wrong."""
    path = Path(bag)
    if not (path / "metadata.yaml").is_file():
        raise FileNotFoundError(f"{path}: no rosbag2 directory (no metadata.yaml)")
    files = sorted(p.name for p in path.iterdir() if p.name != "metadata.yaml")
    with Reader(path) as reader:
        start, end = reader.start_time, reader.end_time
        lines = [
            f"Files:             {', '.join(files)}",
            f"Bag size:          {_size(path)}",
            f"Storage id:        {'mcap' if any(path.glob('*.mcap')) else 'sqlite3'}",
            f"Duration:          {(end - start) * 1e-9 if reader.message_count else 0.0:.6f} s "
            "(receive times)",
            f"Start:             {start} ns",
            f"End:               {end} ns",
            f"Messages:          {reader.message_count}",
        ]
        sim = _sim_span(reader)
        if sim:
            lines.append(f"Sim time:          {sim}")
        lines.append("Topic information:")
        for c in sorted(reader.connections, key=lambda c: c.topic):
            lines.append(f"  {c.topic} | {c.msgtype} | {c.msgcount} messages | {_qos_text(c)}")
    return "\n".join(lines)


def connections(bag: Path | str, topics: Sequence[str] = ()) -> list:
    """The bag's connections of ``topics`` (all when empty); ValueError naming a requested
    topic the bag does not hold."""
    path = Path(bag)
    if not (path / "metadata.yaml").is_file():
        raise FileNotFoundError(f"{path}: no rosbag2 directory (no metadata.yaml)")
    with Reader(path) as reader:
        held = {c.topic for c in reader.connections}
        missing = [t for t in topics if t not in held]
        if missing:
            raise ValueError(f"{bag} holds no {', '.join(missing)} "
                             f"(topics: {', '.join(sorted(held))})")
        return [c for c in reader.connections if not topics or c.topic in topics]


def recorded(bag: Path | str, topics: Sequence[str] = ()) -> Iterator[tuple[object, float, bytes]]:
    """(connection, seconds since the first played message, raw CDR) in receive-time order."""
    played = connections(bag, topics)
    with Reader(Path(bag)) as reader:
        first = None
        for connection, log_time, data in reader.messages(connections=played):
            first = log_time if first is None else first
            yield connection, (log_time - first) * 1e-9, data
