"""``wmr-mj inspect FILE.mcap [--json]``: channels, metadata and metrics recomputed from a recording.

The metrics are recomputed from the logged messages (``/wmr/tracking_error`` and
``/wmr/voltage``, ``/wmr/wheels`` for the wheel rates) with :func:`wmr_mj.metrics.error_metrics`,
so they are those of the logged samples: equal to the run's ``metrics.json`` when every control
tick was logged, and close to it at a lower logging rate (the peaks between two logged samples are
not seen). The metrics over all ticks that the run stored in its metadata are shown beside them.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ConfigError
from .metrics import error_metrics

__all__ = ["cmd_inspect", "read_recording", "Recording", "ChannelInfo"]


@dataclass
class ChannelInfo:
    """One channel of an MCAP file: topic, schema and what was logged on it."""

    id: int
    topic: str
    schema: str
    schema_encoding: str
    message_encoding: str
    metadata: dict
    messages: int = 0
    first_ns: int | None = None
    last_ns: int | None = None

    @property
    def rate_hz(self) -> float | None:
        """Mean message rate ``(count - 1) / (last - first)`` [Hz]; ``None`` below two messages."""
        if self.messages < 2 or self.first_ns is None or self.last_ns == self.first_ns:
            return None
        return (self.messages - 1) / ((self.last_ns - self.first_ns) * 1e-9)


@dataclass
class Recording:
    """What :func:`read_recording` found in a ``run.mcap``.

    Attributes
    ----------
    path : Path
    profile, library : str
        From the MCAP header.
    channels : list of ChannelInfo
    metadata : dict
        Record name -> key/value map.
    attachments : list of dict
        ``name``, ``media_type``, ``size_bytes`` of each attachment.
    compression : list of str
        Compressions of the chunks (empty for an unchunked file).
    chunks : int
    metrics : dict
        Engine -> metrics recomputed from the logged messages.
    metrics_all_ticks : dict
        Engine -> metrics over all ticks as the run stored them (``wmr_mj.engine.<name>``).
    series : dict
        Engine -> ``{"t_s", "ex_m", "ey_m", "dist_m", "voltage_v" (n, 2), "rate_rad_s" (n, 2)}`` arrays.
    """

    path: Path
    profile: str = ""
    library: str = ""
    channels: list = field(default_factory=list)
    metadata: dict = field(default_factory=dict)
    attachments: list = field(default_factory=list)
    compression: list = field(default_factory=list)
    chunks: int = 0
    metrics: dict = field(default_factory=dict)
    metrics_all_ticks: dict = field(default_factory=dict)
    series: dict = field(default_factory=dict)

    @property
    def complete(self) -> bool | None:
        """Whether the writer wrote every message (``wmr_mj.recording``); ``None`` if the record is missing."""
        rec = self.metadata.get("wmr_mj.recording")
        return None if rec is None else rec.get("complete") == "true"


def _engine_of(ch: ChannelInfo) -> str:
    return ch.metadata.get("engine") or "run"


def read_recording(path: str | Path) -> Recording:
    """Read a ``run.mcap`` with the mcap reader: channels, metadata, attachments, recomputed metrics.

    Raises
    ------
    ConfigError
        The file is missing, a folder, or not a readable MCAP file (one line).
    """
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    p = Path(path)
    if not p.exists():
        raise ConfigError(f"FILE: file not found: {p}")
    if p.is_dir():
        raise ConfigError(f"FILE: {p} is a directory, expected a .mcap file")
    rec = Recording(path=p)
    cols: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    try:
        with open(p, "rb") as f:
            reader = make_reader(f)
            header = reader.get_header()
            rec.profile, rec.library = header.profile, header.library
            summary = reader.get_summary()
            if summary is not None:
                rec.chunks = len(summary.chunk_indexes)
                rec.compression = sorted({ci.compression or "none" for ci in summary.chunk_indexes})
            chans: dict[int, ChannelInfo] = {}
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                ch = chans.get(channel.id)
                if ch is None:
                    ch = chans[channel.id] = ChannelInfo(
                        channel.id, channel.topic, schema.name if schema else "", schema.encoding if schema else "",
                        channel.message_encoding, dict(channel.metadata))
                ch.messages += 1
                if ch.first_ns is None:
                    ch.first_ns = message.log_time
                ch.last_ns = message.log_time
                kind = channel.topic.rsplit("/", 1)[-1]
                if channel.topic.endswith(("/wmr/tracking_error", "/wmr/voltage", "/wmr/wheels")):
                    d = json.loads(message.data)
                    c = cols[_engine_of(ch)]
                    if kind == "tracking_error":
                        c["t_s"].append(d["t_s"])
                        c["ex_m"].append(d["ex_m"])
                        c["ey_m"].append(d["ey_m"])
                        c["dist_m"].append(d["dist_m"])
                    elif kind == "voltage":
                        c["voltage_v"].append((d["commanded_v"]["right"], d["commanded_v"]["left"]))
                    else:
                        c["rate_rad_s"].append((d["rate_rad_s"]["right"], d["rate_rad_s"]["left"]))
            # channels without messages are in the summary only
            if summary is not None:
                for cid, channel in summary.channels.items():
                    if cid not in chans:
                        schema = summary.schemas.get(channel.schema_id)
                        chans[cid] = ChannelInfo(cid, channel.topic, schema.name if schema else "",
                                                 schema.encoding if schema else "", channel.message_encoding,
                                                 dict(channel.metadata))
            rec.channels = [chans[k] for k in sorted(chans)]
            f.seek(0)
            reader = make_reader(f)
            for m in reader.iter_metadata():
                rec.metadata[m.name] = dict(m.metadata)
            f.seek(0)
            reader = make_reader(f)
            for a in reader.iter_attachments():
                rec.attachments.append({"name": a.name, "media_type": a.media_type, "size_bytes": len(a.data)})
    except ConfigError:
        raise
    except (McapError, OSError, ValueError, KeyError, TypeError, EOFError, IndexError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ConfigError(f"FILE: {p} is not a readable MCAP recording: {msg}") from None
    except Exception as e:  # noqa: BLE001 - the reader raises struct.error and others on a corrupt file
        raise ConfigError(f"FILE: {p} is not a readable MCAP recording: {type(e).__name__}: {e}") from None
    for engine, c in cols.items():
        s = {k: np.asarray(v, float) for k, v in c.items()}
        rec.series[engine] = s
        if len(s.get("ex_m", [])) and len(s.get("voltage_v", [])):
            m = error_metrics(s["ex_m"], s["ey_m"], s["voltage_v"])
            if len(s.get("rate_rad_s", [])):
                m["max_abs_wheel_rate_rad_s"] = float(np.max(np.abs(s["rate_rad_s"])))
            m["sim_time_s"] = float(s["t_s"][-1])
            m["samples"] = int(len(s["ex_m"]))
            rec.metrics[engine] = m
    for name, md in rec.metadata.items():
        if name.startswith("wmr_mj.engine.") and "metrics_all_ticks" in md:
            try:
                rec.metrics_all_ticks[name[len("wmr_mj.engine."):]] = json.loads(md["metrics_all_ticks"])
            except json.JSONDecodeError:
                pass
    return rec


def _as_json(rec: Recording) -> dict:
    return {
        "file": str(rec.path),
        "profile": rec.profile,
        "library": rec.library,
        "chunks": rec.chunks,
        "compression": rec.compression,
        "complete": rec.complete,
        "channels": [{"topic": c.topic, "schema": c.schema, "schema_encoding": c.schema_encoding,
                      "message_encoding": c.message_encoding, "messages": c.messages, "rate_hz": c.rate_hz,
                      "first_s": None if c.first_ns is None else c.first_ns * 1e-9,
                      "last_s": None if c.last_ns is None else c.last_ns * 1e-9, "engine": c.metadata.get("engine")}
                     for c in rec.channels],
        "metadata": rec.metadata,
        "attachments": rec.attachments,
        "metrics": rec.metrics,
        "metrics_all_ticks": rec.metrics_all_ticks,
    }


def _short(v: str, width: int = 70) -> str:
    lines = v.splitlines()
    if len(lines) > 1:
        return f"({len(lines)} lines, {len(v)} characters)"
    return v if len(v) <= width else v[: width - 3] + "..."


def _print_text(rec: Recording) -> None:
    n_msg = sum(c.messages for c in rec.channels)
    firsts = [c.first_ns for c in rec.channels if c.first_ns is not None]
    lasts = [c.last_ns for c in rec.channels if c.last_ns is not None]
    span = f", {min(firsts) * 1e-9:.3f} .. {max(lasts) * 1e-9:.3f} s" if firsts else ""
    print(f"{rec.path}: {n_msg} messages on {len(rec.channels)} channels, {rec.chunks} chunks "
          f"({', '.join(rec.compression) or 'unchunked'}){span}; "
          f"complete: {'unknown' if rec.complete is None else str(rec.complete).lower()}")
    print()
    w = max([len("topic")] + [len(c.topic) for c in rec.channels])
    ws = max([len("schema")] + [len(c.schema) for c in rec.channels])
    print(f"{'topic':{w}s}  {'schema':{ws}s}  {'encoding':>15s}  {'messages':>8s}  {'rate [Hz]':>9s}")
    for c in rec.channels:
        rate = f"{c.rate_hz:9.2f}" if c.rate_hz is not None else f"{'-':>9s}"
        enc = f"{c.schema_encoding}/{c.message_encoding}"
        print(f"{c.topic:{w}s}  {c.schema:{ws}s}  {enc:>15s}  {c.messages:8d}  {rate}")
    print()
    print("metadata")
    for name, md in rec.metadata.items():
        print(f"  {name}")
        for k, v in md.items():
            print(f"    {k:22s} {_short(v)}")
    if rec.attachments:
        print("attachments")
        for a in rec.attachments:
            print(f"  {a['name']}  {a['media_type']}  {a['size_bytes']} bytes")
    print()
    keys = ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m", "rms_dist_m", "final_dist_m", "max_abs_voltage_v",
            "max_abs_wheel_rate_rad_s", "sim_time_s")
    for engine, m in rec.metrics.items():
        full = rec.metrics_all_ticks.get(engine, {})
        n_ticks = rec.metadata.get(f"wmr_mj.engine.{engine}", {}).get("n_ticks", "?")
        print(f"metrics of {engine:17s} {'recomputed from the log':>24s}" + (f"  {'over all ticks (run)':>24s}" if full else ""))
        print(f"  {'':26s} {str(m['samples']) + ' samples':>24s}" + (f"  {n_ticks + ' ticks':>24s}" if full else ""))
        for k in keys:
            if k in m:
                right = f"  {full[k]:24.9g}" if k in full else ""
                print(f"  {k:26s} {m[k]:24.9g}{right}")


def cmd_inspect(args) -> int:
    """Entry of ``wmr-mj inspect``: ``args.file`` (a .mcap), ``args.json`` (print one JSON object),
    ``args.against`` (a second .mcap: compare the two, see :mod:`wmr_mj.compare_recordings`)."""
    if getattr(args, "against", None):
        from .compare_recordings import cmd_inspect_against

        return cmd_inspect_against(args)
    rec = read_recording(args.file)
    if getattr(args, "json", False):
        print(json.dumps(_as_json(rec), indent=2))
    else:
        _print_text(rec)
    return 0
