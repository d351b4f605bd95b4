"""Scenario round trips, replace, pickling and the mapping of the library's errors."""

import pickle

import numpy as np
import pytest

import uavmilp


@pytest.mark.parametrize(
    "name", ["paper-fig6.toml", "paper-fig6-geo.toml", "radar-tables.toml", "radar-heading.toml"]
)
def test_dict_and_toml_round_trips(scenarios_dir, name):
    s = uavmilp.Scenario.from_toml(scenarios_dir / name)
    d = s.to_dict()
    assert uavmilp.Scenario.from_dict(d, base_dir=scenarios_dir) == s
    assert uavmilp.Scenario.from_toml_str(s.to_toml(), base_dir=scenarios_dir) == s
    assert pickle.loads(pickle.dumps(s)) == s


def test_to_dict_has_the_file_fields(tiny):
    d = tiny.to_dict()
    assert d["name"] == "tiny"
    assert d["time"] == {"dt_s": 20.0, "horizon_steps": 9}
    assert d["radars"][0]["position_km"] == [0.0, 0.5]
    assert "geo" not in d  # absent optional tables are left out, not None


def test_from_dict_accepts_ints_tuples_numpy_and_none(tiny):
    d = tiny.to_dict()
    d["time"]["dt_s"] = 20  # an int for a float field, as TOML allows
    d["mission"]["start_km"] = np.array([-1.5, -1.5])
    d["mission"]["target_km"] = (np.float64(1.5), 1.5)
    d["geo"] = None
    assert uavmilp.Scenario.from_dict(d) == tiny


def test_invalid_value_names_the_field(tiny):
    d = tiny.to_dict()
    d["time"]["dt_s"] = -1.0
    with pytest.raises(uavmilp.ScenarioError) as e:
        uavmilp.Scenario.from_dict(d)
    assert e.value.field == "time.dt_s"
    assert e.value.value == "-1.0"
    assert e.value.expected == "a positive number"
    assert str(e.value) == "<dict>: time.dt_s = -1.0: expected a positive number"
    assert isinstance(e.value, uavmilp.Error)


def test_nan_is_rejected_as_not_finite(tiny):
    d = tiny.to_dict()
    d["radars"][0]["position_km"] = [float("nan"), 0.0]
    with pytest.raises(uavmilp.ScenarioError) as e:
        uavmilp.Scenario.from_dict(d)
    assert e.value.field.startswith("radars[0].position_km"), e.value.field


def test_unknown_field_suggests_the_nearest(tiny):
    d = tiny.to_dict()
    d["vehicle"]["vmax_kmh"] = d["vehicle"].pop("v_max_kmh")
    with pytest.raises(uavmilp.ScenarioError, match=r"did you mean `v_max_kmh`"):
        uavmilp.Scenario.from_dict(d)


def test_wrong_type_quotes_the_field(tiny):
    d = tiny.to_dict()
    d["time"]["dt_s"] = "twenty"
    with pytest.raises(uavmilp.ScenarioError, match=r"dt_s") as e:
        uavmilp.Scenario.from_dict(d)
    assert e.value.field is None  # a parse error, not an invariant


def test_missing_table_is_named(tiny):
    d = tiny.to_dict()
    del d["vehicle"]
    with pytest.raises(uavmilp.ScenarioError, match=r"missing field `vehicle`"):
        uavmilp.Scenario.from_dict(d)


def test_unconvertible_value_names_the_path(tiny):
    d = tiny.to_dict()
    d["objective"]["mu_risk"] = object()
    with pytest.raises(uavmilp.ScenarioError) as e:
        uavmilp.Scenario.from_dict(d)
    assert e.value.field == "objective.mu_risk"


def test_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(uavmilp.ScenarioError, match="cannot read the file"):
        uavmilp.Scenario.from_toml(tmp_path / "none.toml")


def test_replace_returns_a_new_validated_scenario(tiny):
    s = tiny.replace(**{"objective.mu_risk": 50, "radars[0].position_km": [1.0, 2.0]})
    assert s.to_dict()["objective"]["mu_risk"] == 50.0
    assert s.to_dict()["radars"][0]["position_km"] == [1.0, 2.0]
    assert tiny.to_dict()["objective"]["mu_risk"] == 2.0e3  # unchanged
    assert s != tiny
    assert tiny.replace() == tiny


def test_replace_makes_missing_tables_and_removes_with_none(tiny):
    s = tiny.replace(
        **{"geo.origin_lat_deg": 48.0, "geo.origin_lon_deg": 11.0, "geo.origin_alt_m": 500.0}
    )
    assert s.to_dict()["geo"] == {
        "origin_lat_deg": 48.0,
        "origin_lon_deg": 11.0,
        "origin_alt_m": 500.0,
    }
    assert s.replace(geo=None) == tiny


def test_replace_errors_name_the_field(tiny):
    with pytest.raises(uavmilp.ScenarioError) as e:
        tiny.replace(**{"objective.mu_risk": -1.0})
    assert e.value.field == "objective.mu_risk"
    with pytest.raises(uavmilp.ScenarioError, match=r"did you mean `mu_risk`"):
        tiny.replace(**{"objective.mu_rsk": 1.0})
    with pytest.raises(uavmilp.ScenarioError) as e:
        tiny.replace(**{"radars[3].sigma": 1.0})
    assert e.value.field == "radars[3].sigma"
    assert "the list has 1 entries" in e.value.expected
    with pytest.raises(uavmilp.ScenarioError) as e:
        tiny.replace(**{"time..dt_s": 1.0})
    assert e.value.field == "time..dt_s"
