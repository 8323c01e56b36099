"""Pythonic wrapper of the C protocol core (``firmware/core``) through the cffi extension.

The extension ``ground.protocol._wnc_core`` is built by ``make build`` from the core's own
sources (:mod:`ground.protocol._build`); every computation here runs in that C code — this module
only converts arguments, checks return codes and turns structs into Python values.

Classes mirror the core's modules: :class:`Transmitter` (``wnc_tx``), :class:`Receiver`
(``wnc_rx``), :class:`Reconstructor` (``wnc_recon``), :func:`encode_frame` and :class:`Decoder`
(``wnc_codec``), :func:`delay` (``wnc_delay``). Times are integer ticks of a caller-chosen unit,
as in the core.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.protocol.reference import Scheme

try:
    from ground.protocol._wnc_core import ffi, lib
except ImportError as exc:  # pragma: no cover - depends on the build
    raise ImportError(
        f"C binding ground.protocol._wnc_core not built ({exc}): run `make build`"
    ) from exc

__all__ = [
    "CORE_VERSION",
    "CORE_VERSION_STRING",
    "MAX_FRAME_LEN",
    "MAX_GROUP",
    "MAX_SIGNALS",
    "Decoder",
    "DelayResult",
    "Frame",
    "FrameKind",
    "LinkConfig",
    "Mode",
    "Receiver",
    "Reconstructor",
    "Released",
    "Transmitter",
    "WncError",
    "decode_frames",
    "delay",
    "encode_frame",
    "reconstruct_c",
]

#: ``WNC_VERSION_MAJOR``, ``_MINOR``, ``_PATCH`` of the compiled core (``wnc_common.h``).
CORE_VERSION: tuple[int, int, int] = (
    int(lib.WNC_VERSION_MAJOR),
    int(lib.WNC_VERSION_MINOR),
    int(lib.WNC_VERSION_PATCH),
)
#: ``WNC_VERSION_STRING`` of the compiled core, ``"MAJOR.MINOR.PATCH"``.
CORE_VERSION_STRING: str = ffi.string(lib.wncb_version_string).decode("ascii")
#: ``WNC_MAX_SIGNALS`` of the compiled core.
MAX_SIGNALS: int = int(lib.WNC_MAX_SIGNALS)
#: ``WNC_MAX_GROUP`` of the compiled core: most signals in one slot group (one WNC_GROUP frame).
MAX_GROUP: int = int(lib.WNC_MAX_GROUP)
#: ``WNC_FRAME_MAX_LEN``: longest frame the encoder writes.
MAX_FRAME_LEN: int = int(lib.WNC_FRAME_MAX_LEN)
#: ``WNC_RX_FLAG_COMPLETE``: the released vector holds all n_s values of its cycle.
RX_FLAG_COMPLETE: int = int(lib.WNC_RX_FLAG_COMPLETE)

_STATUS_NAMES = {
    int(value): name for name, value in ffi.typeof("enum wnc_status").relements.items()
}


class WncError(RuntimeError):
    """A core function returned a negative status code.

    Parameters
    ----------
    func : str
        Name of the C function.
    code : int
        The returned ``WNC_E_*`` / ``WNC_REJ_*`` code.
    """

    def __init__(self, func: str, code: int) -> None:
        self.code = code
        self.name = _STATUS_NAMES.get(code, str(code))
        super().__init__(f"{func} failed: {self.name} ({code})")


def _check(func: str, rc: int) -> int:
    if rc < 0:
        raise WncError(func, rc)
    return rc


class Mode(IntEnum):
    """Reconstruction modes of the core (``wnc_recon_mode_t``)."""

    ZOH = lib.WNC_RECON_ZOH
    FOH = lib.WNC_RECON_FOH
    LIN_DELAYED = lib.WNC_RECON_LIN_DELAYED
    DQI = lib.WNC_RECON_DQI


_MODE_OF_SCHEME = {
    Scheme.ZOH: Mode.ZOH,
    Scheme.FOH: Mode.FOH,
    Scheme.LIN_DELAYED: Mode.LIN_DELAYED,
    Scheme.DQI: Mode.DQI,
}


class FrameKind(IntEnum):
    """Frame kinds (``wnc_frame_kind_t``)."""

    SLOT = lib.WNC_FRAME_SLOT
    DONE = lib.WNC_FRAME_DONE
    GROUP = lib.WNC_FRAME_GROUP


def _counters(struct: Any) -> dict[str, int]:
    return {name: int(getattr(struct, name)) for name, _ in ffi.typeof(struct).fields}


@dataclass(frozen=True)
class LinkConfig:
    """Configuration of one link (``wnc_link_cfg_t``), identical on both ends.

    Parameters
    ----------
    slot_ticks : int
        Slot length T_s in ticks, divisible by ``repeats``.
    n_signals : int
        Number of values n_s per cycle.
    repeats : int
        Copies r_p per slot (one every T_s / r_p), >= 2.
    link_id, sysid, compid : int
        Link id and MAVLink system/component ids of the transmitter.
    groups : tuple of int
        Signals per slot group, consecutive runs summing to ``n_signals`` (each group one frame
        per slot); empty: one signal per slot, the thesis layout (``n_groups = 0`` in C).
    """

    slot_ticks: int
    n_signals: int
    repeats: int = 2
    link_id: int = 0
    sysid: int = 1
    compid: int = 1
    groups: tuple[int, ...] = ()

    def cdata(self) -> Any:
        """Return a new ``wnc_link_cfg_t *`` with these values (checked by the core).

        Returns
        -------
        cffi.FFI.CData
            Owned pointer to the configuration.

        Raises
        ------
        WncError
            If ``wnc_link_cfg_check`` rejects it.
        """
        cfg = ffi.new(
            "wnc_link_cfg_t *",
            {
                "slot_ticks": self.slot_ticks,
                "n_signals": self.n_signals,
                "repeats": self.repeats,
                "link_id": self.link_id,
                "sysid": self.sysid,
                "compid": self.compid,
            },
        )
        if self.groups:
            if len(self.groups) > MAX_SIGNALS:
                raise WncError("wnc_link_cfg_check", int(lib.WNC_E_CONFIG))
            cfg.n_groups = len(self.groups)
            for g, n in enumerate(self.groups):
                cfg.group_len[g] = n
        _check("wnc_link_cfg_check", lib.wnc_link_cfg_check(cfg))
        return cfg

    @property
    def n_slots(self) -> int:
        """Value slots n_g per cycle (n_s in the thesis layout)."""
        return len(self.groups) or self.n_signals

    @property
    def cycle_ticks(self) -> int:
        """Cycle length (n_g + 1) T_s in ticks."""
        return (self.n_slots + 1) * self.slot_ticks


@dataclass(frozen=True)
class Frame:
    """Content of one frame (``wnc_frame_t``).

    Parameters
    ----------
    kind : FrameKind
        ``SLOT`` (one value), ``GROUP`` (the values of a slot group) or ``DONE`` (end of the
        cycle's value slots).
    cycle : int
        Transmitter cycle counter (uint32).
    link_id : int
        Link identifier (uint8).
    n_slots : int
        Number of value slots n_g of the link (n_s in the thesis layout).
    repeat : int
        Repeat index within the slot (0 … r_p − 1).
    slot : int
        Slot (group) index 0 … n_slots − 1 (``SLOT``, ``GROUP``).
    value : float
        The value, sent as float32 (``SLOT`` only).
    values : tuple of float
        The values of a ``GROUP`` frame, float32 on the wire (``GROUP`` only).
    seq : int
        MAVLink sequence number (uint8).
    sysid, compid : int
        MAVLink system and component ids.

    Notes
    -----
    The encoder does not range-check the fields beyond ``kind`` (``firmware/core/wnc_codec.h``):
    tests use it to build invalid frames.
    """

    kind: FrameKind
    cycle: int
    link_id: int
    n_slots: int
    repeat: int = 0
    slot: int = 0
    value: float = 0.0
    seq: int = 0
    sysid: int = 1
    compid: int = 1
    values: tuple[float, ...] = ()

    def _cdata(self) -> Any:
        values = list(self.values) if self.kind == FrameKind.GROUP else [self.value]
        return ffi.new(
            "wnc_frame_t *",
            {
                "kind": int(self.kind),
                "cycle": self.cycle,
                "value": values[:MAX_GROUP],
                "n_values": len(values) if self.kind == FrameKind.GROUP else 1,
                "link_id": self.link_id,
                "slot": self.slot,
                "repeat": self.repeat,
                "n_slots": self.n_slots,
                "seq": self.seq,
                "sysid": self.sysid,
                "compid": self.compid,
            },
        )

    @classmethod
    def from_fields(
        cls, name: str, fields: dict[str, Any], seq: int = 0, sysid: int = 1, compid: int = 1
    ) -> Frame:
        """The frame of a dialect message given by its ``wnc.xml`` name and fields.

        Parameters
        ----------
        name : str
            ``"WNC_SLOT"``, ``"WNC_GROUP"`` or ``"WNC_DONE"``.
        fields : dict
            The message's fields (``WNC_GROUP``: ``values`` may hold trailing zeros past
            ``n_values``).
        seq, sysid, compid : int
            MAVLink sequence number, system and component ids.

        Returns
        -------
        Frame

        Raises
        ------
        KeyError
            For another message name.
        """
        kind = {"WNC_SLOT": FrameKind.SLOT, "WNC_GROUP": FrameKind.GROUP,
                "WNC_DONE": FrameKind.DONE}[name]  # fmt: skip
        f = dict(fields)
        if kind == FrameKind.GROUP:
            f["values"] = tuple(float(v) for v in f["values"][: f.pop("n_values")])
        return cls(kind=kind, seq=seq, sysid=sysid, compid=compid, **f)

    @classmethod
    def _from_cdata(cls, f: Any) -> Frame:
        kind = FrameKind(f.kind)
        group = kind == FrameKind.GROUP
        values = tuple(float(f.value[i]) for i in range(int(f.n_values))) if group else ()
        return cls(
            kind=kind,
            cycle=int(f.cycle),
            link_id=int(f.link_id),
            n_slots=int(f.n_slots),
            repeat=int(f.repeat),
            slot=int(f.slot),
            value=float(f.value[0]) if kind == FrameKind.SLOT else 0.0,
            seq=int(f.seq),
            sysid=int(f.sysid),
            compid=int(f.compid),
            values=values,
        )


def encode_frame(frame: Frame) -> bytes:
    """Encode a frame with the C codec (``wnc_encode``).

    Parameters
    ----------
    frame : Frame
        Content (not range-checked beyond the kind, as in the core).

    Returns
    -------
    bytes
        The MAVLink 2 frame.
    """
    buf = ffi.new("uint8_t[]", MAX_FRAME_LEN)
    n = ffi.new("size_t *")
    _check("wnc_encode", lib.wnc_encode(frame._cdata(), buf, MAX_FRAME_LEN, n))
    return bytes(ffi.buffer(buf, n[0]))


class Decoder:
    """Incremental byte decoder (``wnc_dec_t``) with the core's rejection counters.

    Parameters
    ----------
    key : bytes, optional
        32-byte link key: accept only frames MAVLink 2 signed with it, newer than the last one
        of their stream (``wnc_dec_set_signing``). ``None``: unsigned frames only.
    """

    def __init__(self, key: bytes | None = None) -> None:
        self._d = ffi.new("wnc_dec_t *")
        self._out = ffi.new("wnc_frame_t *")
        self._res = ffi.new("int *")
        lib.wnc_dec_init(self._d)
        self._key: Any = None  # key and replay state, alive while the decoder points to them
        self._signing: Any = None
        if key is not None:
            if len(key) != 32:
                raise ValueError(f"a link key has 32 bytes, not {len(key)}")
            self._key = ffi.new("uint8_t[32]", list(key))
            self._signing = ffi.new("wnc_signing_t *")
            self._signing.secret_key = self._key
            lib.wnc_dec_set_signing(self._d, self._signing)

    def push(self, data: bytes) -> list[Frame]:
        """Feed bytes; return the frames that completed.

        Parameters
        ----------
        data : bytes
            Any bytes (untrusted).

        Returns
        -------
        list of Frame
            Valid frames, in order. Rejections are only counted (see :attr:`counters`).
        """
        # wnc_dec_push_bytes: the same state machine as byte-by-byte wnc_dec_push, one cffi call
        # per completed or rejected frame instead of one per byte (the co-simulation's delay
        # analysis decodes every frame a run sent).
        frames = []
        buf = ffi.from_buffer("uint8_t[]", data)
        res, d, out = self._res, self._d, self._out
        pos, n = 0, len(buf)
        while pos < n:
            used = lib.wnc_dec_push_bytes(d, buf + pos, n - pos, out, res)
            if used == 0:  # only for invalid arguments, which this object never passes
                raise WncError("wnc_dec_push_bytes", int(res[0]))
            pos += used
            if res[0] == 1:
                frames.append(Frame._from_cdata(out))
        return frames

    @property
    def counters(self) -> dict[str, int]:
        """Decoder counters (``wnc_dec_counters_t``) by name."""
        return _counters(self._d.cnt)

    @property
    def rejected(self) -> int:
        """Total frames rejected (every counter except ``frames_ok`` and ``bytes_discarded``)."""
        c = self.counters
        return sum(v for k, v in c.items() if k not in ("frames_ok", "bytes_discarded"))


def decode_frames(data: bytes) -> list[Frame]:
    """Decode all frames in ``data`` with a fresh :class:`Decoder`.

    Parameters
    ----------
    data : bytes
        Raw bytes.

    Returns
    -------
    list of Frame
        The valid frames.
    """
    return Decoder().push(data)


class Transmitter:
    """Transmitter of thesis §3.2.8 steps 1–8 (``wnc_tx``).

    Parameters
    ----------
    cfg : LinkConfig
        Link configuration.
    t0 : int
        Start instant of the first cycle [ticks].
    first_cycle : int
        Cycle counter of the first cycle.
    """

    def __init__(self, cfg: LinkConfig, t0: int = 0, first_cycle: int = 0) -> None:
        self.cfg = cfg
        self._tx = ffi.new("wnc_tx_t *")
        _check("wnc_tx_init", lib.wnc_tx_init(self._tx, cfg.cdata(), t0, first_cycle))
        self._buf = ffi.new("uint8_t[]", MAX_FRAME_LEN)
        self._len = ffi.new("size_t *")
        self._sample = ffi.new("float[]", MAX_SIGNALS)
        # The key and the signing state, kept alive while the C transmitter points to them.
        self._key: Any = None
        self._signing: Any = None

    def set_signing(self, key: bytes | None, link_id: int = 0, timestamp: int = 1) -> None:
        """Sign every following frame (MAVLink 2 signing, ``wnc_tx_set_signing``), or stop.

        Parameters
        ----------
        key : bytes or None
            The 32-byte secret (:func:`ground.protocol.link_key.load_key`); ``None``: unsigned.
        link_id : int
            MAVLink signing link id (0..255), part of the receiver's replay stream.
        timestamp : int
            First signing timestamp (10 µs units since 2015-01-01, 48 bit); the core adds one
            per frame. A station should start at its wall clock (MAVLink 2), so that its frames
            are newer than those of an earlier session.

        Raises
        ------
        ValueError
            On a key that is not 32 bytes, a link id or timestamp out of range.
        """
        if key is None:
            lib.wnc_tx_set_signing(self._tx, ffi.NULL)
            self._key = self._signing = None
            return
        if len(key) != 32 or not 0 <= link_id <= 255 or not 0 <= timestamp < 1 << 48:
            raise ValueError("signing needs a 32-byte key, link id 0..255, a 48-bit timestamp")
        self._key = ffi.new("uint8_t[32]", list(key))
        self._signing = ffi.new("wnc_signing_t *")
        self._signing.secret_key = self._key
        self._signing.timestamp = timestamp
        self._signing.link_id = link_id
        lib.wnc_tx_set_signing(self._tx, self._signing)

    @property
    def signing_timestamp(self) -> int | None:
        """The signing timestamp the next frame will carry (``None``: frames go unsigned).

        The core increments it by one per signed frame; a station stores it so that its next
        session starts above it (:mod:`ground.station.signing`).
        """
        return None if self._signing is None else int(self._signing.timestamp)

    def tick(self, now: int, sample: NDArray[Any] | list[float]) -> bytes | None:
        """Advance to ``now``; return the frame due, if any.

        Parameters
        ----------
        now : int
            Current instant [ticks], non-decreasing.
        sample : array_like
            The n_s current values (read only when a cycle starts).

        Returns
        -------
        bytes or None
            The frame emitted by this call.
        """
        n = self.cfg.n_signals
        head = sample[:n]
        # double -> C float, one slice copy (tolist: Python floats of a float array without a
        # per-element call)
        floats = head.tolist() if isinstance(head, np.ndarray) and head.dtype.kind == "f" else None
        self._sample[0:n] = floats if floats is not None else [float(v) for v in head]
        rc = lib.wnc_tx_tick(self._tx, now, self._sample, self._buf, MAX_FRAME_LEN, self._len)
        if _check("wnc_tx_tick", rc) == 1:
            return ffi.buffer(self._buf, self._len[0])[:]
        return None

    @property
    def next_due(self) -> int:
        """Instant at which the next frame is due [ticks]."""
        return int(lib.wnc_tx_next_due(self._tx))

    @property
    def counters(self) -> dict[str, int]:
        """Transmitter counters by name."""
        return _counters(self._tx.cnt)


@dataclass(frozen=True)
class Released:
    """A vector released by the receiver (``wnc_rx_out_t``).

    Parameters
    ----------
    cycle : int
        Cycle number of the values (of the held-in cycle when the vector is held).
    t_release : int
        Scheduled release instant ``R_c``, in receiver ticks (uint32, wraps).
    flags : int
        ``WNC_RX_FLAG_*`` bits: complete (0x01), held (0x02), no vector yet (0x04), no
        completion frame (0x08); see ``firmware/core/wnc_rx.h``.
    values : tuple of float
        The n_s values (the last complete vector if held, zeros if none yet).
    """

    cycle: int
    t_release: int
    flags: int
    values: tuple[float, ...] = field(default=())

    @property
    def complete(self) -> bool:
        """True if all n_s values of this cycle arrived."""
        return bool(self.flags & lib.WNC_RX_FLAG_COMPLETE)


class Receiver:
    """Receiver with deterministic release instants (``wnc_rx``).

    Parameters
    ----------
    cfg : LinkConfig
        Link configuration (same as the transmitter's).
    guard_ticks : int
        Constant added to every release instant (< cycle length).
    """

    def __init__(self, cfg: LinkConfig, guard_ticks: int = 0) -> None:
        self.cfg = cfg
        self._rx = ffi.new("wnc_rx_t *")
        _check("wnc_rx_init", lib.wnc_rx_init(self._rx, cfg.cdata(), guard_ticks))
        self._out = ffi.new("wnc_rx_out_t *")
        self._t_next = ffi.new("uint32_t *")

    def push_bytes(self, now: int, data: bytes) -> int:
        """Feed bytes that arrived at ``now``; return the number of frames stored.

        Parameters
        ----------
        now : int
            Arrival instant [receiver ticks].
        data : bytes
            Raw bytes (untrusted).

        Returns
        -------
        int
            Frames stored.
        """
        return _check("wnc_rx_push_bytes", lib.wnc_rx_push_bytes(self._rx, now, data, len(data)))

    def push_frame(self, now: int, frame: Frame) -> int:
        """Offer one decoded frame; return 1 if stored, 0 if ignored, <0 if rejected.

        Parameters
        ----------
        now : int
            Arrival instant [receiver ticks].
        frame : Frame
            The frame.

        Returns
        -------
        int
            The core's return code (``WNC_REJ_SLOT_RANGE`` is returned, not raised).
        """
        return int(lib.wnc_rx_push_frame(self._rx, now, frame._cdata()))

    def tick(self, now: int) -> Released | None:
        """Release the vector whose instant has come, if any.

        Parameters
        ----------
        now : int
            Current instant [receiver ticks]; call at every tick.

        Returns
        -------
        Released or None
            The released vector.
        """
        if _check("wnc_rx_tick", lib.wnc_rx_tick(self._rx, now, self._out)) != 1:
            return None
        o = self._out
        return Released(
            cycle=int(o.cycle),
            t_release=int(o.t_release),
            flags=int(o.flags),
            values=tuple(float(o.value[i]) for i in range(self.cfg.n_signals)),
        )

    def tick_in_place(self, now: int) -> tuple[int, int, int] | None:
        """:meth:`tick` without building a :class:`Released` (the per-tick path of a node).

        The released values stay in the receiver, for :meth:`Reconstructor.push_released`.

        Parameters
        ----------
        now : int
            Current instant [receiver ticks]; call at every tick.

        Returns
        -------
        (cycle, t_release, flags) or None
            As the fields of :class:`Released`; None if nothing was released.
        """
        o = self._out
        if _check("wnc_rx_tick", lib.wnc_rx_tick(self._rx, now, o)) != 1:
            return None
        return o.cycle, o.t_release, o.flags

    def slots_due(self, now: int, values: NDArray[np.float64]) -> int:
        """Value slots of the cycle that :meth:`tick_in_place` at ``now`` is about to release.

        Reads the documented read-only fields of ``wnc_rx_t`` (the cycle being collected) before
        the release, which keeps only the whole vector or the held one: a state estimator uses
        the rows of an incomplete cycle.

        Parameters
        ----------
        now : int
            Current instant [receiver ticks], before this tick's :meth:`tick_in_place`.
        values : ndarray of float64, shape (n_signals,)
            Written with the values of the slots present (the others are left as they are).

        Returns
        -------
        int
            Bit mask of the value slots present (bit i: slot i); -1 if no release is due at
            ``now`` (or the receiver is not locked).
        """
        t = self._t_next
        if lib.wnc_rx_next_release(self._rx, t) != 1 or ((now - t[0]) & 0xFFFFFFFF) >= 1 << 31:
            return -1
        rx = self._rx
        b = rx.buf[rx.cur & 1]
        if not b.used:
            return 0
        mask = int(b.mask)
        for i in range(self.cfg.n_signals):
            if mask >> i & 1:
                values[i] = b.value[i]
        return mask

    @property
    def next_release(self) -> int | None:
        """Scheduled release instant of the cycle being collected (None until locked)."""
        t = ffi.new("uint32_t *")
        return int(t[0]) if lib.wnc_rx_next_release(self._rx, t) == 1 else None

    @property
    def counters(self) -> dict[str, int]:
        """Receiver counters by name."""
        return _counters(self._rx.cnt)

    @property
    def decoder_counters(self) -> dict[str, int]:
        """Counters of the receiver's byte decoder (CRC, length, id rejections)."""
        return _counters(self._rx.dec.cnt)


class Reconstructor:
    """Signal reconstruction of thesis §3.2.9 (``wnc_recon``).

    Parameters
    ----------
    n_signals : int
        Number of signals.
    period_ticks : int
        Sampling period T [ticks].
    """

    def __init__(self, n_signals: int, period_ticks: int) -> None:
        self.n_signals = n_signals
        self._r = ffi.new("wnc_recon_t *")
        _check("wnc_recon_init", lib.wnc_recon_init(self._r, n_signals, period_ticks))
        self._vec = ffi.new("float[]", MAX_SIGNALS)
        self._out = ffi.new("float[]", MAX_SIGNALS)
        #: Output of :meth:`eval_in_place` (float32, written by the C core, no copy).
        self.values = np.zeros(n_signals, dtype=np.float32)
        self._values_c = ffi.from_buffer("float[]", self.values, require_writable=True)

    def push(self, t_k: int, vec: NDArray[Any] | list[float] | tuple[float, ...]) -> None:
        """Push the sample vector taken (released) at ``t_k``.

        Parameters
        ----------
        t_k : int
            Instant of the sample [ticks].
        vec : array_like
            ``n_signals`` values.
        """
        for i in range(self.n_signals):
            self._vec[i] = float(vec[i])
        _check("wnc_recon_push", lib.wnc_recon_push(self._r, t_k, self._vec))

    def push_released(self, rx: Receiver) -> None:
        """Push the vector ``rx`` released last (:meth:`Receiver.tick_in_place`), without a copy.

        Parameters
        ----------
        rx : Receiver
            A receiver of ``n_signals`` values whose last tick released a complete vector.
        """
        out = rx._out
        _check("wnc_recon_push", lib.wnc_recon_push(self._r, out.t_release, out.value))

    def eval_in_place(self, mode: Mode, t: int) -> bool:
        """:meth:`eval` into :attr:`values` (the per-tick path of a node).

        Parameters
        ----------
        mode : Mode
            Scheme.
        t : int
            Instant [ticks].

        Returns
        -------
        bool
            True if ``t`` was outside the latest period (stale).

        Raises
        ------
        WncError
            ``WNC_E_NOTREADY`` before enough samples were pushed.
        """
        rc = lib.wnc_recon_eval(self._r, int(mode), t, self._values_c)
        return _check("wnc_recon_eval", rc) == 1

    def eval(self, mode: Mode, t: int) -> tuple[NDArray[np.float32], bool]:
        """Evaluate the reconstruction at ``t``.

        Parameters
        ----------
        mode : Mode
            Scheme.
        t : int
            Instant [ticks].

        Returns
        -------
        values : numpy.ndarray of float32
            Reconstructed signals.
        stale : bool
            True if ``t`` was outside the latest period and the local time was clamped.

        Raises
        ------
        WncError
            ``WNC_E_NOTREADY`` before enough samples were pushed.
        """
        rc = _check("wnc_recon_eval", lib.wnc_recon_eval(self._r, int(mode), t, self._out))
        values = np.frombuffer(ffi.buffer(self._out, 4 * self.n_signals), dtype=np.float32)
        return values.copy(), rc == 1


def reconstruct_c(
    scheme: Scheme,
    samples: NDArray[np.float64],
    period_ticks: int,
    grid_ticks: NDArray[np.int64],
    first_index: int,
    offset_ticks: int | None = None,
) -> NDArray[np.float64]:
    """Same contract as :func:`ground.protocol.reference.reconstruct`, computed by the C core.

    The samples are converted to float32 (the wire format), pushed into a ``wnc_recon_t`` at
    ``t_j = offset + (first_index + j) T`` and the core's ``wnc_recon_eval`` is called at
    every grid instant ``offset + grid`` (one C loop: ``_sweep.c``). Ticks are taken modulo 2^32.

    Parameters
    ----------
    scheme : Scheme
        Reconstruction scheme.
    samples : numpy.ndarray
        ``samples[j] = phi((first_index + j) T)``.
    period_ticks : int
        T [ticks].
    grid_ticks : numpy.ndarray of int
        Ascending evaluation instants [ticks], none before sample ``first_index + 2``.
    first_index : int
        Sample index of ``samples[0]``.
    offset_ticks : int, optional
        Tick offset added to every instant (default: ``-first_index * T``, so the first sample is
        at tick 0). Any value works if the core's time arithmetic is wrap-safe.

    Returns
    -------
    numpy.ndarray
        Reconstructed signal (float32 values, returned as float64).
    """
    if offset_ticks is None:
        offset_ticks = -first_index * period_ticks
    samples32 = np.ascontiguousarray(samples, dtype=np.float32)
    mask = 0xFFFFFFFF
    grid = ((np.asarray(grid_ticks, dtype=np.int64) + offset_ticks) & mask).astype(np.uint32)
    grid = np.ascontiguousarray(grid)
    t0 = (offset_ticks + first_index * period_ticks) & mask
    out = np.empty(grid.size, dtype=np.float32)
    rc = lib.wncb_recon_sweep(
        int(_MODE_OF_SCHEME[scheme]),
        ffi.from_buffer("float[]", samples32),
        samples32.size,
        t0,
        period_ticks,
        ffi.from_buffer("uint32_t[]", grid),
        grid.size,
        ffi.from_buffer("float[]", out, require_writable=True),
    )
    _check("wncb_recon_sweep", rc)
    return out.astype(np.float64)


@dataclass(frozen=True)
class DelayResult:
    """Cycle length and per-direction delay of a link, from the core's ``wnc_delay``.

    Parameters
    ----------
    n_signals : int
        Number of signals n_s per cycle.
    ts_s : float
        Slot length T_s, in s.
    rp : int
        Copies per slot r_p.
    n_groups : int
        Slot groups n_g (value slots per cycle; n_s in the thesis layout).
    mode : str
        Name of the reconstruction :class:`Mode` (``"DQI"``, ``"ZOH"``, ...).
    tick_s : float
        Tick ``T_s / r_p``, in s.
    cycle_ticks : int
        Cycle length ``(n_g + 1) r_p`` in ticks.
    tau_ticks : int
        Per-direction delay in ticks.
    cycle_s : float
        Cycle length ``(n_g + 1) T_s``, in s.
    tau_s : float
        Per-direction delay, in s (``3 (n_g + 1) T_s`` for DQI).
    """

    n_signals: int
    ts_s: float
    rp: int
    n_groups: int
    mode: str
    tick_s: float
    cycle_ticks: int
    tau_ticks: int
    cycle_s: float
    tau_s: float


def delay(
    n_signals: int,
    ts_s: float,
    rp: int = 2,
    mode: Mode = Mode.DQI,
    n_groups: int | None = None,
) -> DelayResult:
    """Per-direction delay ``tau = 3 (n_g + 1) T_s`` (DQI) computed by the C core.

    Seconds come from ``wnc_delay_tau_s`` (the cycle length is its value for ZOH, whose extra
    delay is 0); ticks from ``wnc_delay_cycle_ticks`` / ``wnc_delay_tau_ticks`` with the tick
    ``T_s / r_p`` (one transmission sub-slot), after ``wnc_link_cfg_check`` accepted r_p.

    Parameters
    ----------
    n_signals : int
        Number of signals n_s per cycle.
    ts_s : float
        Slot length T_s [s].
    rp : int
        Copies per slot r_p (>= 2).
    mode : Mode
        Reconstruction scheme at the receiver (DQI adds 2 cycles, LIN_DELAYED 1).
    n_groups : int, optional
        Slot groups n_g, 1 … n_s (default n_s: one signal per slot, the thesis layout).

    Returns
    -------
    DelayResult
        Cycle and delay in seconds and in ticks of ``T_s / r_p``.

    Raises
    ------
    WncError
        For arguments the core rejects (``WNC_E_CONFIG`` also for n_g outside 1 … n_s).

    Examples
    --------
    >>> r = delay(6, 0.01, 2)
    >>> round(r.cycle_s, 12), round(r.tau_s, 12), r.tau_ticks
    (0.07, 0.21, 42)
    >>> r = delay(6, 0.035, 2, n_groups=1)
    >>> round(r.cycle_s, 12), round(r.tau_s, 12), r.tau_ticks
    (0.07, 0.21, 12)
    """
    n_g = n_signals if n_groups is None else n_groups
    LinkConfig(slot_ticks=rp, n_signals=n_signals, repeats=rp).cdata()
    if not 1 <= n_g <= n_signals:
        raise WncError("wnc_link_cfg_check", int(lib.WNC_E_CONFIG))
    out_s = ffi.new("double *")
    _check("wnc_delay_tau_s", lib.wnc_delay_tau_s(n_g, ts_s, int(Mode.ZOH), out_s))
    cycle_s = float(out_s[0])
    _check("wnc_delay_tau_s", lib.wnc_delay_tau_s(n_g, ts_s, int(mode), out_s))
    tau_s = float(out_s[0])
    out_t = ffi.new("uint32_t *")
    _check("wnc_delay_cycle_ticks", lib.wnc_delay_cycle_ticks(n_g, rp, out_t))
    cycle_ticks = int(out_t[0])
    _check("wnc_delay_tau_ticks", lib.wnc_delay_tau_ticks(n_g, rp, int(mode), out_t))
    return DelayResult(
        n_signals=n_signals,
        ts_s=ts_s,
        rp=rp,
        n_groups=n_g,
        mode=mode.name,
        tick_s=ts_s / rp,
        cycle_ticks=cycle_ticks,
        tau_ticks=int(out_t[0]),
        cycle_s=cycle_s,
        tau_s=tau_s,
    )
