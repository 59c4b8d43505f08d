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
