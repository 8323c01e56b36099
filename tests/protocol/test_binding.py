"""The cffi binding: cdef coverage of the headers, delay function, reconstruction through C."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.protocol import core
from ground.protocol._build import DEFINES, HEADERS, INCLUDE_DIRS
from ground.protocol._cdef import host_cc
from ground.protocol.fig33 import fig33_rows
from ground.protocol.reference import Scheme, reconstruct, test_signal

runner = CliRunner()

_PROTOTYPE = re.compile(r"^[A-Za-z_][\w \t\*]*?\b(wnc_\w+)\s*\(", re.MULTILINE)


def _declared_functions() -> set[str]:
    names: set[str] = set()
    for header in HEADERS:
        text = re.sub(r"/\*.*?\*/", "", header.read_text(), flags=re.DOTALL)
        # The signing API is bound too (the binding is built with DEFINES, WNC_WITH_SIGNING=1);
        # checked for the configuration every build has.
        text = re.sub(r"#if WNC_WITH_SIGNING.*?#endif", "", text, flags=re.DOTALL)
        names.update(m.group(1) for m in _PROTOTYPE.finditer(text) if "#define" not in m.group(0))
    return names


def test_every_public_function_is_bound() -> None:
    """The cdef is derived from the headers; check no declared function went missing."""
    declared = _declared_functions()
    assert {"wnc_encode", "wnc_dec_push", "wnc_rx_tick", "wnc_recon_eval"} <= declared
    missing = sorted(n for n in declared if not hasattr(core.lib, n))
    assert missing == []


_STRUCTS = ["wnc_link_cfg_t", "wnc_frame_t", "wnc_dec_t", "wnc_tx_t", "wnc_rx_t", "wnc_rx_out_t",
            "wnc_recon_t"]  # fmt: skip


def test_struct_sizes_match_a_plain_c_build(tmp_path: Path) -> None:
    """Independent of cffi: gcc's sizeof of each public struct equals what the binding uses."""
    src = tmp_path / "sizes.c"
    src.write_text(
        '#include <stdio.h>\n#include "wnc.h"\nint main(void) {\n'
        + "".join(f'printf("%zu\\n", sizeof({t}));\n' for t in _STRUCTS)
        + "return 0; }\n"
    )
    exe = tmp_path / "sizes"
    includes = [f"-I{d}" for d in INCLUDE_DIRS]
    # With the binding's defines (WNC_WITH_SIGNING=1: the structs carry the signing state).
    cmd = [*host_cc(), "-std=c99", *DEFINES, *includes, str(src), "-o", str(exe)]
    subprocess.run(cmd, check=True)
    sizes = [int(x) for x in subprocess.run([str(exe)], capture_output=True, text=True,
                                            check=True).stdout.split()]  # fmt: skip
    assert sizes == [core.ffi.sizeof(t) for t in _STRUCTS]


# Thesis values: ch. 4 uses tau = 0.12 s for 3 commands and 0.21 s for 6 measurements, ch. 6
# 0.09 s for 2 commands, all with T_s = 10 ms (READING.md, "The delay every chapter uses").
# Independent closed form: cycle = (n_s + 1) T_s, tau_DQI = 3 cycle; ticks of T_s / r_p.
@pytest.mark.parametrize(
    ("n_s", "rp", "thesis_tau_s"), [(3, 2, 0.12), (6, 2, 0.21), (2, 2, 0.09), (6, 5, 0.21)]
)
def test_delay_matches_thesis_and_closed_form(n_s: int, rp: int, thesis_tau_s: float) -> None:
    r = core.delay(n_s, 0.01, rp)
    assert r.tau_s == pytest.approx(thesis_tau_s, abs=1e-12)
    assert r.cycle_s == pytest.approx((n_s + 1) * 0.01, abs=1e-12)
    assert (r.cycle_ticks, r.tau_ticks) == ((n_s + 1) * rp, 3 * (n_s + 1) * rp)


@pytest.mark.parametrize(("mode", "factor"), [(core.Mode.ZOH, 1), (core.Mode.LIN_DELAYED, 2)])
def test_delay_of_other_modes(mode: core.Mode, factor: int) -> None:
    r = core.delay(4, 0.02, 2, mode)
    assert r.tau_s == pytest.approx(factor * 5 * 0.02, abs=1e-12)


@pytest.mark.parametrize(("n_s", "ts", "rp"), [(0, 0.01, 2), (6, 0.01, 1), (6, -0.01, 2)])
def test_delay_rejects_bad_arguments(n_s: int, ts: float, rp: int) -> None:
    with pytest.raises(core.WncError):
        core.delay(n_s, ts, rp)


def test_cli_protocol_delay_json() -> None:
    """Acceptance (issue 2): the command and keys of the issue text."""
    result = runner.invoke(
        app, ["protocol", "delay", "--n-signals", "6", "--ts", "0.01", "--rp", "2", "--json"]
    )
    assert result.exit_code == 0, result.output

    data = loads_strict(result.stdout)
    assert data["cycle_s"] == pytest.approx(0.07, abs=1e-12)
    assert data["tau_s"] == pytest.approx(0.21, abs=1e-12)


def test_cli_protocol_delay_error_exit_code() -> None:
    result = runner.invoke(
        app, ["protocol", "delay", "--n-signals", "6", "--ts", "0.01", "--rp", "1"]
    )
    assert result.exit_code != 0
    assert "error" in result.output


# Cross-check C (float32) against the numpy reference (float64). Tolerance 2^-20 ~ 9.5e-7 on
# signals bounded by 1: inputs rounded to float32 (2^-24 relative) and a handful of float32
# operations in the Newton form (measured: < 2e-7).
@pytest.mark.parametrize("scheme", list(Scheme))
def test_c_reconstruction_matches_reference(scheme: Scheme) -> None:
    m, first = 100, -3
    grid = np.arange(0, 20_001, dtype=np.int64)
    k = np.arange(first, grid[-1] // m + 1)
    samples = test_signal(k * m * 1e-3)
    c_out = core.reconstruct_c(scheme, samples, m, grid, first)
    ref = reconstruct(scheme, samples, m, grid, first)
    np.testing.assert_allclose(c_out, ref, rtol=0, atol=2.0**-20)


@pytest.mark.parametrize("offset", [2**32 - 12_345, 2**31 - 50, 7])
def test_c_reconstruction_is_wrap_safe(offset: int) -> None:
    """Same output, bit for bit, when the tick counter wraps around 2^32 during the run."""
    m, first = 50, -3
    grid = np.arange(0, 30_000, 3, dtype=np.int64)
    samples = test_signal(np.arange(first, 30_000 // m + 1) * m * 1e-3)
    base = core.reconstruct_c(Scheme.DQI, samples, m, grid, first)
    shifted = core.reconstruct_c(Scheme.DQI, samples, m, grid, first, offset_ticks=offset)
    np.testing.assert_array_equal(base, shifted)


def test_c_dqi_error_is_third_order() -> None:
    """DQI through C: log-log slope of p(T) for T = 10..40 ms is 3 +- 0.1 (numpy gives 2.995)."""
    periods = [0.01, 0.02, 0.03, 0.04]
    rows = fig33_rows(core.reconstruct_c, periods_s=periods, horizon_s=10.0, grid_s=1e-4)
    slope = np.polyfit(np.log(periods), np.log([r["delayed_quadratic_pct"] for r in rows]), 1)[0]
    assert slope == pytest.approx(3.0, abs=0.1)


def test_reconstructor_contract() -> None:
    r = core.Reconstructor(2, 10)
    r.push(0, [1.0, -1.0])
    with pytest.raises(core.WncError, match="NOTREADY"):
        r.eval(core.Mode.DQI, 0)
    r.push(10, [2.0, -2.0])
    r.push(20, [4.0, -4.0])
    values, stale = r.eval(core.Mode.DQI, 25)  # theta through (0,1), (1,2), (2,4) at s = 0.5
    np.testing.assert_allclose(values, [1.375, -1.375], rtol=1e-7)
    assert not stale
    values, stale = r.eval(core.Mode.ZOH, 45)
    assert stale and values[0] == 4.0


def test_cli_reproduce_fig33_json(tmp_path: Path) -> None:
    """Acceptance (issue 2): rows for T = 0.1..0.5 s; DQI beats ZOH and FOH at every T."""

    result = runner.invoke(app, ["reproduce", "fig3.3", "--json", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    data = loads_strict(result.stdout)
    rows = {round(r["T_s"], 3): r for r in data["rows"]}
    assert {0.1, 0.2, 0.3, 0.4, 0.5} <= set(rows)
    for r in rows.values():
        assert r["delayed_quadratic_pct"] < min(r["zoh_pct"], r["foh_pct"])
        assert {"linear_delayed_pct", "delayed_quadratic_uncompensated_pct"} <= set(r)
    assert data["max_abs_diff_c_vs_numpy"] < 2.0**-20
    assert (tmp_path / "fig3_3.csv").read_text().startswith("T_s,")
    assert (tmp_path / "fig3_3.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
