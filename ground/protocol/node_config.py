"""The plant-side node described once: link timing, signals, scaling, safe values.

``firmware/config/<plant>.toml`` is the single description from which the firmware's
configuration header (:func:`render_header`), the bench-link DBC (:func:`bench_database`) and the
ground station's link parameters are all derived, so that the two ends cannot disagree.

Run ``python -m ground.protocol.node_config header|dbc|core-flags CONFIG.toml OUT`` to generate
the files (the firmware build does this; see mk/firmware.mk).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import struct
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "ADC_CHANNELS",
    "BENCH_ACTUATOR_BASE_ID",
    "BENCH_SENSOR_BASE_ID",
    "BENCH_STATUS_ID",
    "CONFIG_DIR",
    "MAX_GROUP_SIGNALS",
    "SCHEMA",
    "Command",
    "Measured",
    "NodeConfig",
    "bench_database",
    "load_node_config",
    "render_header",
]

CONFIG_DIR = Path(__file__).resolve().parents[2] / "firmware" / "config"

# Bench-link CAN identifiers (11-bit). Two float32 signals per 8-byte frame.
BENCH_SENSOR_BASE_ID = 0x100
BENCH_ACTUATOR_BASE_ID = 0x200
BENCH_STATUS_ID = 0x300

#: Largest slot group: the length of WNC_GROUP's values array in ``wnc.xml``, the most float32
#: values whose signed MAVLink 2 frame (10 + 9 + 4·20 + 2 + 13 = 114 B) fits one IEEE 802.15.4
#: PSDU of 127 B with the 11 B MAC overhead of ``emulator/radio/data/truetime_default.toml``.
MAX_GROUP_SIGNALS = 20


@dataclass(frozen=True)
class Measured:
    """A measured signal: name (the plant's), unit, ADC channel and scaling.

    Parameters
    ----------
    name : str
        Signal name, the plant's measured name (``"psi1_m"``).
    unit : str
        SI unit, as text.
    adc_channel : int
        ADC input the board reads it from (unique within a node).
    scale : float
        Signal value per ADC count, in ``unit``/count.
    offset : float
        Signal value at 0 counts, in ``unit``: value = ``offset + scale · counts``.
    sigma : float
        Sensor noise standard deviation, in ``unit`` (>= 0; 0: noiseless), for the ground's
        state estimator and the emulator's sensor model.
    quant_step : float
        Quantization step of the value, in ``unit`` (>= 0; 0: none; the ADC's is ``scale``).
    """

    name: str
    unit: str
    adc_channel: int
    scale: float
    offset: float
    sigma: float = 0.0
    quant_step: float = 0.0


@dataclass(frozen=True)
class Command:
    """A command: name (the plant's input), unit, PWM channel, range and safe value.

    Parameters
    ----------
    name : str
        Command name, the plant's input name (``"w1_rad_s"``).
    unit : str
        SI unit, as text.
    pwm_channel : int
        PWM output the board drives (unique within a node).
    min, max : float
        Range, in ``unit``; commands are saturated to it, and it spans the PWM duty range.
    safe : float
        Value output in the safe state, in ``unit`` (within ``[min, max]``).
    """

    name: str
    unit: str
    pwm_channel: int
    min: float
    max: float
    safe: float


@dataclass(frozen=True)
class NodeConfig:
    """Everything both ends of the links must agree on (see ``firmware/config/*.toml``).

    Parameters
    ----------
    plant : str
        Plant registry name (:mod:`plants.registry`).
    slot_s : float
        Slot length T_s of the transmission scheme, in s (§3.2.8).
    repeats : int
        Copies r_p of each slot, one every T_s / r_p (>= 2).
    uplink_id, downlink_id : int
        Link ids of the measured signals (plant → ground) and of the commands (ground → plant).
    guard_s : float
        Constant added to every release instant, in s (``wnc_rx.h``).
    safe_after_cycles : int
        Downlink cycles without a complete command vector before the outputs go safe.
    tick_hz : int
        Firmware time base, in ticks per second.
    radio_baud, bench_baud : int
        UART baud rates of the radio module and of the bench link, in bit/s.
    sysid, compid : int
        MAVLink system and component ids of the node.
    measured : tuple of Measured
        Measured signals, in the plant's ``measured_names`` order.
    commands : tuple of Command
        Commands, in the plant's input order.
    estimator : str
        State estimator of the ground node on the measured signals: ``"none"`` (default),
        ``"kf"`` or ``"ukf"`` (:mod:`ground.node.estimation`).
    measured_groups, command_groups : tuple of tuple of str
        Slot groups of each direction (signal names; consecutive runs of the signal order); each
        group travels in one frame per slot. Empty: one signal per slot, the thesis layout.
    name : str
        Name of the node description: the file's stem (``"quadrotor-grouped"``), set by
        :func:`load_node_config`; empty for a description built in code. Several descriptions
        may share one plant, so build products (the host image of ``emulator/node``) are named
        after it, not after ``plant`` (:attr:`node_name`).
    """

    plant: str
    slot_s: float
    repeats: int
    uplink_id: int
    downlink_id: int
    guard_s: float
    safe_after_cycles: int
    tick_hz: int
    radio_baud: int
    bench_baud: int
    sysid: int
    compid: int
    measured: tuple[Measured, ...]
    commands: tuple[Command, ...]
    estimator: str = "none"
    measured_groups: tuple[tuple[str, ...], ...] = ()
    command_groups: tuple[tuple[str, ...], ...] = ()
    name: str = ""

    @property
    def node_name(self) -> str:
        """The description's name, or the plant's when it has none (built in code)."""
        return self.name or self.plant

    @property
    def sub_s(self) -> float:
        """Sub-slot T_s / r_p: the firmware's tick period."""
        return self.slot_s / self.repeats

    @property
    def slot_ticks(self) -> int:
        """T_s in firmware ticks."""
        return round(self.slot_s * self.tick_hz)

    @property
    def uplink_group_lens(self) -> tuple[int, ...]:
        """Signals per slot group of the measured-signal link (all 1 in the thesis layout)."""
        return tuple(len(g) for g in self.measured_groups) or (1,) * len(self.measured)

    @property
    def downlink_group_lens(self) -> tuple[int, ...]:
        """Signals per slot group of the command link (all 1 in the thesis layout)."""
        return tuple(len(g) for g in self.command_groups) or (1,) * len(self.commands)

    @property
    def uplink_link_groups(self) -> tuple[int, ...]:
        """``LinkConfig.groups`` of the measured-signal link (``()``: the thesis layout)."""
        return tuple(len(g) for g in self.measured_groups)

    @property
    def downlink_link_groups(self) -> tuple[int, ...]:
        """``LinkConfig.groups`` of the command link (``()``: the thesis layout)."""
        return tuple(len(g) for g in self.command_groups)

    def uplink_cycle_s(self) -> float:
        """Cycle length (n_g + 1) T_s of the measured-signal link (n_g = n_meas ungrouped)."""
        return (len(self.uplink_group_lens) + 1) * self.slot_s

    def downlink_cycle_s(self) -> float:
        """Cycle length (n_g + 1) T_s of the command link (n_g = n_cmd ungrouped)."""
        return (len(self.downlink_group_lens) + 1) * self.slot_s

    def uplink_tau_s(self) -> float:
        """Per-direction delay 3 (n_g + 1) T_s of the measured signals (DQI, thesis §3.2.9)."""
        return 3.0 * self.uplink_cycle_s()

    def downlink_tau_s(self) -> float:
        """Per-direction delay 3 (n_g + 1) T_s of the commands (DQI, thesis §3.2.9)."""
        return 3.0 * self.downlink_cycle_s()


def _groups(path: Path, raw: Any, kind: str, names: list[str]) -> tuple[tuple[str, ...], ...]:
    """Check the ``[groups]`` entry of one direction; () when absent (one signal per slot)."""
    if raw is None:
        return ()
    where = f"{path}: groups.{kind}"
    if not isinstance(raw, list) or not raw or not all(
        isinstance(g, list) and g and all(isinstance(n, str) for n in g) for g in raw
    ):
        raise ValueError(f"{where} must be a non-empty list of non-empty lists of signal names")
    flat = [n for g in raw for n in g]
    unknown = [n for n in flat if n not in names]
    if unknown:
        raise ValueError(f"{where} names {unknown[0]!r}, not a {kind} signal of this node")
    if flat != names:
        raise ValueError(
            f"{where} must list every {kind} signal once, in the signal order, as consecutive runs"
        )
    big = [g for g in raw if len(g) > MAX_GROUP_SIGNALS]
    if big:
        raise ValueError(
            f"{where}: a group of {len(big[0])} signals does not fit one frame"
            f" (at most {MAX_GROUP_SIGNALS})"
        )
    return tuple(tuple(g) for g in raw)


#: PIC32MK1024MCM100 analog inputs with an ADCDATAn register (tests/firmware/data/
#: pic32mk1024mcm100_dfp.txt, "adc_data"): 0–27, 33–41, 45–53. A channel in a hole (28–32,
#: 42–44) reads address space without a register and returns 0 silently; AVR boards use 0–15.
ADC_CHANNELS = frozenset([*range(0, 28), *range(33, 42), *range(45, 54)])
#: PWM outputs a node may name (the boards' output compare units; AVR Mega: 12, PIC32: 16).
PWM_CHANNEL_MAX = 15

_F = float("inf")
#: The schema: for every table, its keys with (type, lowest, highest, lowest excluded). A key not
#: listed is refused (a typo must not be ignored); optional keys are in :data:`_OPTIONAL`.
SCHEMA: dict[str, dict[str, tuple[type, float, float, bool]]] = {
    "": {"plant": (str, 0, 0, False)},
    "link": {
        "slot_s": (float, 0.0, 10.0, True),
        "repeats": (int, 2, 255, False),
        "uplink_id": (int, 0, 255, False),
        "downlink_id": (int, 0, 255, False),
        "guard_s": (float, 0.0, 10.0, False),
        "safe_after_cycles": (int, 1, 1000, False),
    },
    "firmware": {
        "tick_hz": (int, 1, 100_000_000, False),
        "radio_baud": (int, 300, 10_000_000, False),
        "bench_baud": (int, 300, 10_000_000, False),
        "sysid": (int, 1, 255, False),
        "compid": (int, 1, 255, False),
    },
    "measured": {
        "name": (str, 0, 0, False),
        "unit": (str, 0, 0, False),
        "adc_channel": (int, 0, max(ADC_CHANNELS), False),
        "scale": (float, -_F, _F, False),
        "offset": (float, -_F, _F, False),
    },
    "command": {
        "name": (str, 0, 0, False),
        "unit": (str, 0, 0, False),
        "pwm_channel": (int, 0, PWM_CHANNEL_MAX, False),
        "min": (float, -_F, _F, False),
        "max": (float, -_F, _F, False),
        "safe": (float, -_F, _F, False),
    },
}
#: Top-level tables (one) and arrays of tables (several).
_TABLES = ("link", "firmware")
_ARRAYS = ("measured", "command")
#: Optional keys per table, checked where they are read (load_node_config): slot groups
#: (issue 16), the ground node's estimator and the sensors' noise model (issue 20).
_OPTIONAL: dict[str, tuple[str, ...]] = {
    "": ("groups", "estimator"),
    "measured": ("sigma", "quant_step"),
}


def _check_table(path: Path, where: str, table: object, kind: str) -> None:
    """Keys, types and ranges of one table against :data:`SCHEMA` (``ValueError``, one line)."""
    if not isinstance(table, dict):
        raise ValueError(f"{path}: {where} must be a table")
    schema = SCHEMA[kind]
    optional = _OPTIONAL.get(kind, ())
    extra = set(table) - set(schema) - set(optional)
    extra -= set(_TABLES + _ARRAYS) if kind == "" else set()
    if extra:
        known = ", ".join((*schema, *optional))
        raise ValueError(f"{path}: {where}: unknown key {sorted(extra)[0]!r}; known: {known}")
    for key, (typ, lo, hi, lo_open) in schema.items():
        name = f"{where}.{key}" if where else key
        if key not in table:
            raise ValueError(f"{path}: missing {name}")
        v = table[key]
        if typ is str:
            if not isinstance(v, str) or not v:
                raise ValueError(f"{path}: {name} must be a non-empty string, got {v!r}")
            continue
        ok_type = isinstance(v, int) if typ is int else isinstance(v, int | float)
        if isinstance(v, bool) or not ok_type:
            raise ValueError(
                f"{path}: {name} must be {'an integer' if typ is int else 'a number'}, got {v!r}"
            )
        if not (math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi):
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]" if math.isfinite(hi) else "finite"
            raise ValueError(f"{path}: {name} must be in {rng}, got {v!r}")


def _check_schema(path: Path, raw: dict) -> None:
    _check_table(path, "", raw, "")
    for key in _TABLES:
        if key not in raw:
            raise ValueError(f"{path}: missing table [{key}]")
        _check_table(path, key, raw[key], key)
    for key in _ARRAYS:
        items = raw.get(key)
        if not isinstance(items, list) or not items:
            raise ValueError(f"{path}: needs at least one [[{key}]] table")
        for i, item in enumerate(items):
            _check_table(path, f"{key}[{i}]", item, key)
            if key == "measured" and item["adc_channel"] not in ADC_CHANNELS:
                raise ValueError(
                    f"{path}: {key}[{i}].adc_channel {item['adc_channel']} has no ADC data "
                    "register on the PIC32MK (valid: 0-27, 33-41, 45-53)"
                )
            if key == "measured" and item["scale"] == 0:
                raise ValueError(f"{path}: {key}[{i}].scale must not be 0")


def load_node_config(path_or_plant: str | Path) -> NodeConfig:
    """Load and check a node description (a path, or a plant name in ``firmware/config``).

    Parameters
    ----------
    path_or_plant : str or pathlib.Path
        A TOML file, or (without a suffix) a plant name: ``firmware/config/<plant>.toml``.

    Returns
    -------
    NodeConfig

    Raises
    ------
    ValueError
        On a TOML syntax error, an unknown or missing key, a value of the wrong type or outside
        its range (:data:`SCHEMA`; an ADC channel without a PIC32 data register, a zero slot
        or tick rate), T_s not a whole number of ticks divisible by r_p, a command
        whose range is empty (min >= max), whose safe value lies outside [min, max],
        duplicate channels, an unknown estimator, or a negative or non-finite sensor sigma or
        quantization step.
    FileNotFoundError
        If the file does not exist.

    Examples
    --------
    >>> cfg = load_node_config("crane")
    >>> cfg.repeats, len(cfg.measured), len(cfg.commands), round(cfg.sub_s, 6)
    (2, 5, 3, 0.005)
    """
    path = Path(path_or_plant)
    if not path.suffix:
        path = CONFIG_DIR / f"{path_or_plant}.toml"
    try:
        with path.open("rb") as fh:
            raw = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML ({exc})") from None
    _check_schema(path, raw)
    try:
        link, fw = raw["link"], raw["firmware"]
        cfg = NodeConfig(
            plant=raw["plant"],
            slot_s=float(link["slot_s"]),
            repeats=int(link["repeats"]),
            uplink_id=int(link["uplink_id"]),
            downlink_id=int(link["downlink_id"]),
            guard_s=float(link["guard_s"]),
            safe_after_cycles=int(link["safe_after_cycles"]),
            tick_hz=int(fw["tick_hz"]),
            radio_baud=int(fw["radio_baud"]),
            bench_baud=int(fw["bench_baud"]),
            sysid=int(fw["sysid"]),
            compid=int(fw["compid"]),
            measured=tuple(Measured(**m) for m in raw["measured"]),
            commands=tuple(Command(**c) for c in raw["command"]),
            estimator=str(raw.get("estimator", "none")),
            name=path.stem,
        )
    except (KeyError, TypeError) as exc:
        raise ValueError(f"{path}: incomplete node description ({exc})") from None
    groups = raw.get("groups", {})
    if not isinstance(groups, dict) or set(groups) - {"measured", "command"}:
        raise ValueError(f"{path}: [groups] takes only the keys measured and command")
    cfg = dataclasses.replace(
        cfg,
        measured_groups=_groups(
            path, groups.get("measured"), "measured", [m.name for m in cfg.measured]
        ),
        command_groups=_groups(
            path, groups.get("command"), "command", [c.name for c in cfg.commands]
        ),
    )
    ticks = cfg.slot_s * cfg.tick_hz
    if cfg.repeats < 2:
        raise ValueError(f"{path}: repeats (r_p) must be >= 2")
    if abs(ticks - round(ticks)) > 1e-9 * ticks or round(ticks) % cfg.repeats:
        raise ValueError(f"{path}: T_s = {cfg.slot_s} s is not a multiple of r_p ticks")
    for c in cfg.commands:
        if not c.min < c.max:
            raise ValueError(f"{path}: range of {c.name} is empty: min {c.min} >= max {c.max}")
        if not c.min <= c.safe <= c.max:
            raise ValueError(f"{path}: safe value of {c.name} outside [{c.min}, {c.max}]")
    if cfg.estimator not in ("none", "kf", "ukf"):
        raise ValueError(f"{path}: estimator must be none, kf or ukf, not {cfg.estimator!r}")
    for m in cfg.measured:
        if not (0.0 <= m.sigma < math.inf and 0.0 <= m.quant_step < math.inf):
            raise ValueError(f"{path}: sigma and quant_step of {m.name} must be finite and >= 0")
    for kind, chans in (
        ("ADC", [m.adc_channel for m in cfg.measured]),
        ("PWM", [c.pwm_channel for c in cfg.commands]),
    ):
        if len(set(chans)) != len(chans):
            raise ValueError(f"{path}: duplicate {kind} channel")
    return cfg


def _c_float(x: float) -> str:
    # Nine significant digits round-trip any float32; keep a '.' so that C reads a float literal.
    text = f"{struct.unpack('<f', struct.pack('<f', x))[0]:.9g}"
    return (text if any(ch in text for ch in ".e") else text + ".0") + "f"


def _group_macros(
    link: str, groups: tuple[tuple[str, ...], ...], lens: tuple[int, ...]
) -> list[str]:
    # n_groups 0 is the core's thesis layout (WNC_SLOT frames): kept when no groups are given.
    lens_c = ", ".join(f"{n}u" for n in lens) if groups else "0u"
    return [
        f"#define WNC_APP_{link}_SLOTS {len(lens)}u /* value slots n_g per cycle */",
        f"#define WNC_APP_{link}_N_GROUPS {len(groups)}u",
        f"#define WNC_APP_{link}_GROUP_LEN {{ {lens_c} }}",
    ]


def render_header(cfg: NodeConfig, source: str, key: bytes | None = None) -> str:
    """C header ``wnc_app_config.h`` for the firmware application.

    Parameters
    ----------
    cfg : NodeConfig
        The node description.
    source : str
        Name of the description it came from, written in the "generated from" comment.
    key : bytes, optional
        The 32-byte link key (:func:`ground.protocol.link_key.load_key`): written as
        ``WNC_APP_SIGN_KEY``, which the images built with ``WNC_WITH_SIGNING=1`` verify command
        frames with. ``None``: no key macro (a signing build then stops with ``#error``).

    Returns
    -------
    str
        The header text (``WNC_APP_*`` macros; floats as float32 literals that round-trip).
    """
    n_m, n_c = len(cfg.measured), len(cfg.commands)
    lines = [
        f"/* Generated by ground/protocol/node_config.py from {source}: do not edit. */",
        "#ifndef WNC_APP_CONFIG_H",
        "#define WNC_APP_CONFIG_H",
        "",
        f"#define WNC_APP_N_MEASURED {n_m}u",
        f"#define WNC_APP_N_COMMANDS {n_c}u",
        f"#define WNC_APP_TICK_HZ {cfg.tick_hz}ul",
        f"#define WNC_APP_SLOT_TICKS {cfg.slot_ticks}ul",
        f"#define WNC_APP_REPEATS {cfg.repeats}u",
        f"#define WNC_APP_UPLINK_ID {cfg.uplink_id}u",
        f"#define WNC_APP_DOWNLINK_ID {cfg.downlink_id}u",
        f"#define WNC_APP_GUARD_TICKS {round(cfg.guard_s * cfg.tick_hz)}ul",
        f"#define WNC_APP_SAFE_AFTER_CYCLES {cfg.safe_after_cycles}u",
        *_group_macros("UPLINK", cfg.measured_groups, cfg.uplink_group_lens),
        *_group_macros("DOWNLINK", cfg.command_groups, cfg.downlink_group_lens),
        f"#define WNC_APP_RADIO_BAUD {cfg.radio_baud}ul",
        f"#define WNC_APP_BENCH_BAUD {cfg.bench_baud}ul",
        f"#define WNC_APP_SYSID {cfg.sysid}u",
        f"#define WNC_APP_COMPID {cfg.compid}u",
        f"#define WNC_APP_BENCH_SENSOR_BASE_ID 0x{BENCH_SENSOR_BASE_ID:03x}u",
        f"#define WNC_APP_BENCH_ACTUATOR_BASE_ID 0x{BENCH_ACTUATOR_BASE_ID:03x}u",
        f"#define WNC_APP_BENCH_STATUS_ID 0x{BENCH_STATUS_ID:03x}u",
        "",
        "/* Per-signal tables, in the order of the TOML file (= the plant's signal order). */",
        "#define WNC_APP_ADC_CHANNELS { "
        + ", ".join(f"{m.adc_channel}u" for m in cfg.measured)
        + " }",
        "#define WNC_APP_ADC_SCALE { " + ", ".join(_c_float(m.scale) for m in cfg.measured) + " }",
        "#define WNC_APP_ADC_OFFSET { "
        + ", ".join(_c_float(m.offset) for m in cfg.measured)
        + " }",
        "#define WNC_APP_PWM_CHANNELS { "
        + ", ".join(f"{c.pwm_channel}u" for c in cfg.commands)
        + " }",
        "#define WNC_APP_CMD_MIN { " + ", ".join(_c_float(c.min) for c in cfg.commands) + " }",
        "#define WNC_APP_CMD_MAX { " + ", ".join(_c_float(c.max) for c in cfg.commands) + " }",
        "#define WNC_APP_CMD_SAFE { " + ", ".join(_c_float(c.safe) for c in cfg.commands) + " }",
        "",
    ]
    if key is not None:
        if len(key) != 32:
            raise ValueError(f"a link key has 32 bytes, not {len(key)}")
        lines += [
            "/* MAVLink 2 signing secret of the command link (the key file): secret. */",
            "#define WNC_APP_SIGN_KEY { " + ", ".join(f"0x{b:02x}u" for b in key) + " }",
            "",
        ]
    lines += ["#endif /* WNC_APP_CONFIG_H */", ""]
    return "\n".join(lines)


def bench_database(cfg: NodeConfig):  # -> cantools.database.can.Database
    """The bench-link frames as a cantools database (written out as DBC).

    Sensor frames ``SENSORS_k`` (host -> board) and actuator frames ``ACTUATORS_k`` (board ->
    host) carry two IEEE float32 signals each, little-endian; ``STATUS`` reports the low byte of
    the release counter, the safe state, whether a complete cycle was ever released, the
    incomplete-cycle count and the tick instant of the values.

    Parameters
    ----------
    cfg : NodeConfig
        The node description (signal names and units, in order).

    Returns
    -------
    cantools.database.can.Database
        Frames with ids from :data:`BENCH_SENSOR_BASE_ID`, :data:`BENCH_ACTUATOR_BASE_ID` and
        :data:`BENCH_STATUS_ID`.
    """
    from cantools.database.can import Database, Message, Signal
    from cantools.database.conversion import BaseConversion

    as_float = BaseConversion.factory(is_float=True)

    def float_pairs(base: int, prefix: str, names: list[str], units: list[str], sender: str):
        msgs = []
        for k in range(0, len(names), 2):
            sigs = [
                Signal(name=n, start=32 * j, length=32, byte_order="little_endian",
                       conversion=as_float, unit=u)
                for j, (n, u) in enumerate(zip(names[k : k + 2], units[k : k + 2], strict=True))
            ]  # fmt: skip
            msgs.append(Message(frame_id=base + k // 2, name=f"{prefix}_{k // 2}",
                                length=4 * len(sigs), signals=sigs, senders=[sender]))  # fmt: skip
        return msgs

    messages = float_pairs(
        BENCH_SENSOR_BASE_ID, "SENSORS",
        [m.name for m in cfg.measured], [m.unit for m in cfg.measured], "HOST",
    ) + float_pairs(
        BENCH_ACTUATOR_BASE_ID, "ACTUATORS",
        [c.name for c in cfg.commands], [c.unit for c in cfg.commands], "BOARD",
    )  # fmt: skip
    status = [
        Signal(name="released", start=0, length=8),  # low byte of the release counter
        Signal(name="safe", start=8, length=1),
        Signal(name="have_complete", start=9, length=1),
        Signal(name="incomplete", start=16, length=16),
        Signal(name="tick", start=32, length=32, unit="tick"),
    ]
    messages.append(Message(frame_id=BENCH_STATUS_ID, name="STATUS", length=8, signals=status,
                            senders=["BOARD"]))  # fmt: skip
    return Database(messages=messages)


def main(argv: list[str] | None = None) -> None:
    """``python -m ground.protocol.node_config header|dbc|core-flags CONFIG.toml OUT``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (``sys.argv[1:]`` when ``None``).
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kind", choices=["header", "dbc", "core-flags"])
    ap.add_argument("config", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--key", type=Path, help="link key file (wnc keys new) for the header")
    args = ap.parse_args(argv)
    try:
        cfg = load_node_config(args.config)
    except (ValueError, OSError) as exc:
        raise SystemExit(f"error: {exc}") from None
    key = None
    if args.key is not None:
        from ground.protocol.link_key import KeyFileError, load_key

        try:
            key = load_key(args.key)
        except KeyFileError as exc:
            raise SystemExit(f"error: {exc}") from None
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if args.kind == "header":
        # Mode 0600: the header carries the secret when a key is given.
        text = render_header(cfg, str(args.config), key)
        args.out.touch(mode=0o600)
        args.out.chmod(0o600 if key is not None else 0o644)
        args.out.write_text(text)
    elif args.kind == "core-flags":
        # The AVR port compiles slot groups out unless asked (firmware/avr/wnc_config_avr.h).
        largest = max((*cfg.uplink_group_lens, *cfg.downlink_group_lens), default=1)
        args.out.write_text(f"-DWNC_MAX_GROUP={largest}\n")
    else:
        args.out.write_text(bench_database(cfg).as_dbc_string())


if __name__ == "__main__":
    main()
