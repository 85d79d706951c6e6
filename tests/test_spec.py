"""Spec loading: units converted once to SI, names checked, hashes stable."""

from __future__ import annotations

import pytest

from workbench.spec import SpecError, load_preset, load_spec, to_si


def test_quantities_are_converted_to_si():
    assert to_si("72 km/h", "m/s", "f", "k") == pytest.approx(20.0, rel=1e-12)
    assert to_si("200 kN/m", "N/m", "f", "k") == pytest.approx(2e5, rel=1e-12)
    assert to_si("1.5 kN*s/m", "N*s/m", "f", "k") == pytest.approx(1500.0, rel=1e-12)
    assert to_si(400, "kg", "f", "k") == 400.0  # bare numbers are already SI


def test_wrong_dimension_names_file_key_and_expected_unit():
    with pytest.raises(SpecError) as err:
        to_si("3 kg", "N/m", "p.toml", "parameters.tyre_stiffness")
    text = str(err.value)
    assert text.startswith("p.toml: parameters.tyre_stiffness: '3 kg' has dimension [mass]")
    assert "N/m" in text


def test_damper_spec_loads_in_si():
    spec = load_spec("problems/damper_tuning.toml")
    assert spec.name == "damper_tuning"
    assert spec.parameters["tyre_stiffness"] == pytest.approx(2e5)
    damping = next(v for v in spec.variables if v.name == "damping")
    assert (damping.lower, damping.upper, damping.baseline) == pytest.approx((100.0, 1e4, 1500.0))
    assert [o.name for o in spec.objectives] == ["accel_wk_rms"]
    assert spec.study is not None and spec.study.seeds == list(range(30))


def test_hash_depends_on_the_problem_not_on_how_it_is_written(tmp_path, spec_text):
    a = tmp_path / "a.toml"
    b = tmp_path / "b.toml"
    a.write_text(spec_text)
    b.write_text(spec_text.replace('sprung_mass = "400 kg"', "sprung_mass = 400.0")
                 .replace("repeats = 30", "repeats = 3"))
    assert load_spec(a).sha256 == load_spec(b).sha256
    c = tmp_path / "c.toml"
    c.write_text(spec_text.replace('sprung_mass = "400 kg"', 'sprung_mass = "401 kg"'))
    assert load_spec(c).sha256 != load_spec(a).sha256


def test_every_shipped_spec_and_preset_validates():
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    for path in sorted((root / "problems").glob("*.toml")):
        load_spec(path).build()
    for path in sorted((root / "solvers").glob("*.toml")):
        assert load_preset(path).name == path.stem
