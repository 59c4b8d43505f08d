"""``hammer_gym.calibrate``: the same run as ``hammer calibrate``, its files read back, and bad
input refused with the file and key named."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import hammer_gym
from hammer_gym import ConfigError

SPEC = """
[search]
seed = 2
budget = {budget}

[[parameter]]
name = "k_g"
keys = ["hammer.toml:mount.stiffness"]
lower = 250.0
upper = 450.0

[[target]]
name = "Exp 2 B joint 7"
experiment = "exp2"
controller = "B"
quantity = "tau"
joint = 7
value = 11.0
"""


def test_calibrate_writes_and_returns_the_report(tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.format(budget=12))
    out = tmp_path / "out"
    report = hammer_gym.calibrate(spec, out=out)
    assert report["partial"] is False
    on_disk = json.loads((out / "report.json").read_text())
    assert on_disk["parameters"] == report["parameters"]
    k = report["parameters"][0]["value"]
    assert 250.0 <= k <= 450.0
    hammer = (out / "config" / "hammer.toml").read_text()
    mount = hammer[hammer.index("[mount]") :]
    found = re.search(r"^stiffness = (\S+)$", mount, re.MULTILINE)
    assert found is not None and float(found.group(1)) == k, mount
    target = report["targets"][0]
    assert abs(target["relative_error"]) < 0.1, target
    # Seeded: the same arguments give the same report (but its wall time).
    again = hammer_gym.calibrate(spec)
    assert again["parameters"] == report["parameters"]
    assert again["targets"] == report["targets"]


def test_calibrate_refuses_bad_input(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match=r"missing\.toml"):
        hammer_gym.calibrate(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.format(budget=4).replace("lower = 250.0", "lower = 500.0"))
    with pytest.raises(ConfigError, match=r"parameter\[0\]\.lower"):
        hammer_gym.calibrate(bad)
    ok = tmp_path / "ok.toml"
    ok.write_text(SPEC.format(budget=4))
    with pytest.raises(ValueError, match="budget"):
        hammer_gym.calibrate(ok, budget=0)
    with pytest.raises(FileNotFoundError, match="config_dir"):
        hammer_gym.calibrate(ok, config_dir=tmp_path / "nowhere")


LOG_SPEC = """
[search]
seed = 4
budget = 16

[[parameter]]
name = "k_g"
keys = ["hammer.toml:mount.stiffness"]
lower = 250.0
upper = 450.0
log = true

[[log]]
name = "exp2 B"
file = "logs/franka_B_1.csv"
experiment = "exp2"
controller = "B"
signals = ["tau_J", "force"]
joints = [4, 7]
"""


def test_calibrate_fits_a_logged_strike(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    hammer_gym.experiment("exp2", presets=["B"], trials=1, out=logs, franka_logs=True)
    log = logs / "franka_B_1.csv"
    header = log.read_text().splitlines()[0].split(",")
    assert header[:2] == ["time", "q1"] and header[-1] == "force"
    assert "tau_ext_hat_filtered7" in header
    spec = tmp_path / "spec.toml"
    spec.write_text(LOG_SPEC)
    report = hammer_gym.calibrate(spec)
    (entry,) = report["logs"]
    # (tau_J of joints 4 and 7, and the force) x 61 ticks
    assert entry["name"] == "exp2 B" and entry["samples"] == 3 * 61
    # The logged trial has the experiment's trial variation (sensor noise, a 1 mm plate error),
    # the fit's simulation none: the trace error stays well above zero but bounded.
    assert 0.0 < entry["rms_normalized_error"] < 0.3, entry
    assert 250.0 <= report["parameters"][0]["value"] <= 450.0
    # A bad log is a ConfigError naming the file, the line and the column.
    rows = log.read_text().splitlines()
    cells = rows[5].split(",")
    cells[3] = "nan"
    rows[5] = ",".join(cells)
    log.write_text("\n".join(rows) + "\n")
    with pytest.raises(ConfigError, match=r"franka_B_1\.csv.*line 6, column q3.*finite"):
        hammer_gym.calibrate(spec)
