"""Problem files: every shipped file loads; every kind of bad input names its field."""
import math

import pytest
import yaml

from codesign.problem import ProblemError, load_problem, parse_override

from .conftest import PROBLEMS

SHIPPED = ["reference", "hard_stop", "body_drag", "symmetric", "viscous"]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_problems_load(name):
    p = load_problem(PROBLEMS / f"{name}.yaml")
    assert p.name == name


def test_reference_encodes_model_md(reference):
    """Every number of MODEL.md, read back from problems/reference.yaml."""
    r = reference
    assert (r.mechanism.links, r.mechanism.link_length_cm, r.mechanism.plate_height_cm) == (5, 2, 2)
    assert r.stroke.period_s == pytest.approx(60 / 52, rel=1e-15)
    assert r.stroke.amplitude_deg == 180
    assert r.design.spring == "asymmetric" and r.design.smoothing_rad == 0.01
    assert r.design.k_stop == 5000 and r.joint_values("damping") == (0.1,) * 4
    assert r.body.drag_N == 0 and r.body.drag_smoothing_cm_s == 1
    g = r.medium.granular
    assert r.medium.law == "granular" and r.medium.depth_scale == 1
    assert (g.C_S, g.C_F, g.gamma0, g.z_mid_cm, g.eps_cm_s) == (0.12, 0.05, 0.2, 14, 1)
    assert r.simulation.steps_per_cycle >= 400


def test_variants_differ_from_reference_only_where_named(reference):
    hs = load_problem(PROBLEMS / "hard_stop.yaml")
    assert hs.design.spring == "hard_stop" and hs.joint_values("theta_low_deg") == (-45.0,) * 4
    assert load_problem(PROBLEMS / "body_drag.yaml").body.drag_N == 11
    v = load_problem(PROBLEMS / "viscous.yaml").medium.viscous
    assert v.C_perp / v.C_par == 2


def _write(tmp_path, raw):
    f = tmp_path / "p.yaml"
    f.write_text(raw if isinstance(raw, str) else yaml.safe_dump(raw))
    return f


def _raw():
    return yaml.safe_load((PROBLEMS / "reference.yaml").read_text())


BAD = [
    ("design.k_minus", -3.0, r"design\.k_minus: must be a finite number >= 0 N·cm/rad, got -3\.0"),
    ("design.k_plus", math.inf, r"design\.k_plus: .*>= 0.*got inf"),
    ("design.k_plus", "stiff", r"design\.k_plus: must be a finite number >= 0 N·cm/rad, got 'stiff'"),
    ("design.k_minus", [100, 100, 100], r"design\.k_minus: must be a number or a list of 4 values.*got a list of 3"),
    ("design.k_minus", [100, -1, 100, 100], r"design\.k_minus\[1\]: .*>= 0.*got -1"),
    ("stroke.period_s", 0, r"stroke\.period_s: must be a finite number > 0 s, got 0"),
    ("stroke.period_s", -1.0, r"stroke\.period_s: .*> 0 s, got -1\.0"),
    ("design.spring", "bouncy", r"design\.spring: must be one of asymmetric, symmetric, hard_stop, got 'bouncy'"),
    ("design.theta_low_deg", 10, r"design\.theta_low_deg: .*in \[-180, 0\] deg, got 10"),
    ("design.damping", -0.1, r"design\.damping: .*>= 0"),
    ("body.drag_N", -1, r"body\.drag_N: .*got -1"),
    ("medium.depth_scale", 0, r"medium\.depth_scale: must be a finite number in \(0, 100\], got 0"),
    ("simulation.cycles", 0, r"simulation\.cycles: must be an integer in \[1, 100000\], got 0"),
    ("simulation.steps_per_cycle", 401, r"simulation\.steps_per_cycle: must be an even integer"),
    ("mechanism.links", 1, r"mechanism\.links: must be an integer in \[2, 50\], got 1"),
    ("medium.granular.gamma0", 2.0, r"medium\.granular\.gamma0: .*\(0, 1\.5708\) rad, got 2\.0"),
]


@pytest.mark.parametrize("key,value,match", BAD, ids=[f"{k}={v}" for k, v, _ in BAD])
def test_bad_values_name_field_range_and_value(tmp_path, key, value, match):
    with pytest.raises(ProblemError, match=match):
        load_problem(_write(tmp_path, _raw()), [f"{key}={yaml.safe_dump(value).strip().removesuffix('...').strip()}"])


def test_unknown_key_is_an_error(tmp_path):
    raw = _raw()
    raw["design"]["k_mnius"] = 3
    with pytest.raises(ProblemError, match=r"design\.k_mnius: unknown key \(accepted: spring, "):
        load_problem(_write(tmp_path, raw))
    raw = _raw()
    raw["extra"] = {}
    with pytest.raises(ProblemError, match=r"extra: unknown key"):
        load_problem(_write(tmp_path, raw))


def test_missing_field_is_an_error(tmp_path):
    raw = _raw()
    del raw["design"]["k_plus"]
    with pytest.raises(ProblemError, match=r"design\.k_plus: required field is missing"):
        load_problem(_write(tmp_path, raw))
    raw = _raw()
    del raw["medium"]
    with pytest.raises(ProblemError, match=r"medium: required field is missing"):
        load_problem(_write(tmp_path, raw))


def test_malformed_yaml(tmp_path):
    with pytest.raises(ProblemError, match=r"malformed YAML"):
        load_problem(_write(tmp_path, "name: [unclosed\n  design: {"))
    with pytest.raises(ProblemError, match=r"top level"):
        load_problem(_write(tmp_path, "- a list\n- not a mapping\n"))


def test_symmetric_requires_equal_stiffness(tmp_path):
    with pytest.raises(ProblemError, match=r"design\.k_minus: must equal design\.k_plus"):
        load_problem(PROBLEMS / "symmetric.yaml", ["design.k_minus=5"])


def test_override_parses_yaml_lists(reference):
    assert parse_override("design.k_minus=[700,47,28,12]") == ("design.k_minus", [700, 47, 28, 12])
    p = load_problem(PROBLEMS / "reference.yaml", ["design.k_minus=[700,47,28,12]"])
    assert p.joint_values("k_minus") == (700, 47, 28, 12)
    with pytest.raises(ProblemError, match=r"must have the form dotted\.key=VALUE"):
        parse_override("design.k_minus")
    with pytest.raises(ProblemError, match=r"design\.k_minus: value .* is not valid YAML"):
        parse_override("design.k_minus=[1,")


def test_replace_revalidates(reference):
    assert reference.replace(**{"body.drag_N": 2}).body.drag_N == 2
    with pytest.raises(ProblemError, match=r"body\.drag_N"):
        reference.replace(**{"body.drag_N": -2})


@pytest.mark.parametrize("text,value", [("1e2", 100.0), ("1e+2", 100.0), ("2.5E-1", 0.25),
                                        ("1.0e2", 100.0), ("100", 100)])
def test_scientific_notation_is_a_number(text, value):
    p = load_problem(PROBLEMS / "reference.yaml", [f"design.k_minus={text}"])
    assert p.design.k_minus == value


def test_a_budget_in_scientific_notation_is_accepted():
    from codesign.nlp import load_options
    o = load_options(PROBLEMS / "reference.yaml", [f"codesign.torque_budget_N2cm2={1e20!r}"])
    assert o.torque_budget_N2cm2 == 1e20 and o.objective == "max_displacement_within_budget"


def test_a_key_given_twice_is_an_error(tmp_path):
    text = (PROBLEMS / "reference.yaml").read_text().replace("  k_minus: 100", "  k_minus: 100\n  k_minus: 50")
    with pytest.raises(ProblemError, match=r"malformed YAML .*duplicate key 'k_minus'"):
        load_problem(_write(tmp_path, text))


@pytest.mark.parametrize("name", ["../../x", "/tmp/x", "a/b", ".hidden", "", " "])
def test_a_problem_name_cannot_write_outside_the_results_folder(tmp_path, name):
    raw = _raw()
    raw["name"] = name
    with pytest.raises(ProblemError, match=r"name: must be letters, digits"):
        load_problem(_write(tmp_path, raw))
