"""Params: Table I defaults, units and validation."""

import dataclasses
import math
import re

import pytest

import pinmm
from pinmm import ParameterError, Params

TABLE_I = dict(c1=120.0, c2=80.0, c=0.2, e=0.2, k1=1200.0, k2=800.0, wavelength=0.3, v=0.3,
               I_G=2.0, b=0.4, a=1.0, l1=0.7, m_B=20.0, m1=4.0, U0=0.03, v_f=0.3, m2=3.0,
               l2=0.7, g=9.81)


def test_defaults_are_table_I():
    p = Params()
    assert p.to_dict() == TABLE_I
    assert p.total_mass == 27.0


def test_every_field_has_a_unit_and_is_documented():
    units = Params.units()
    assert set(units) == set(TABLE_I)
    assert units["k1"] == "N/m" and units["c1"] == "N s/m" and units["I_G"] == "kg m^2"
    for name in TABLE_I:
        assert f"{name}:" in Params.__doc__, name


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Params().k1 = 3.0


def test_static_preload_lever_rule():
    p = Params()
    n1, n2 = p.static_preload
    assert math.isclose(n1 + n2, p.m_B * p.g, rel_tol=1e-15)
    assert math.isclose(n1 * p.b, n2 * (p.a - p.b), rel_tol=1e-14)  # moments about the CoM


@pytest.mark.parametrize("name", ["m_B", "I_G", "a", "k1", "k2", "l1", "l2", "m1", "m2",
                                  "wavelength"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_positive_fields(name, value):
    with pytest.raises(ParameterError) as exc:
        Params(**{name: value})
    msg = str(exc.value)
    assert name in msg and repr(value) in msg and "> 0" in msg


@pytest.mark.parametrize("name", ["c1", "c2", "U0", "v", "v_f", "g"])
def test_nonnegative_fields(name):
    Params(**{name: 0.0})  # allowed
    with pytest.raises(ParameterError, match=rf"{name} = -0.5 .*>= 0"):
        Params(**{name: -0.5})


@pytest.mark.parametrize("name", list(TABLE_I))
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite(name, value):
    with pytest.raises(ParameterError, match=rf"{name} = .*finite"):
        Params(**{name: value})


@pytest.mark.parametrize("b", [-0.1, 1.2])
def test_b_outside_wheelbase(b):
    with pytest.raises(ParameterError, match=r"b = .* \[0, a\] = \[0, 1.0\]"):
        Params(b=b)


def test_b_at_the_ends_is_allowed():
    Params(b=0.0)
    Params(b=1.0)


def test_not_a_number():
    with pytest.raises(ParameterError, match="k1 = 'stiff'"):
        Params(k1="stiff")
    with pytest.raises(ParameterError, match="must be a number"):
        Params(m1=True)


def test_parameter_error_is_value_error_and_pinmm_error():
    with pytest.raises(ValueError):
        Params(k1=-1)
    with pytest.raises(pinmm.PinmmError):
        Params(k1=-1)


def test_replace_and_assignments():
    p = Params().replace(k1=1500.0)
    assert p.k1 == 1500.0 and p.k2 == 800.0
    assert Params.from_assignments(["k1=1500", "c1=100"]) == Params(k1=1500.0, c1=100.0)
    with pytest.raises(ParameterError, match="unknown parameter.*'kk'"):
        Params().replace(kk=1.0)
    with pytest.raises(ParameterError, match="NAME=VALUE"):
        Params.from_assignments(["k1"])
    with pytest.raises(ParameterError, match="k1 = 'abc'"):
        Params.from_assignments(["k1=abc"])
    with pytest.raises(ParameterError, match="k1 = -5.0"):
        Params.from_assignments(["k1=-5"])


def test_unknown_field_is_a_parameter_error_listing_the_valid_names():
    with pytest.raises(ParameterError) as exc:
        Params(zz=1)
    msg = str(exc.value)
    assert "unknown parameter(s) ['zz']" in msg
    assert f"valid names are {list(TABLE_I_ORDER)}" in msg
    with pytest.raises(ValueError, match=r"\['kk', 'zz'\]"):  # every unknown name, sorted
        Params(zz=1, k1=1500.0, kk=2)


def test_surplus_or_doubled_values_are_parameter_errors():
    with pytest.raises(ParameterError, match="at most 19 positional values .*got 20"):
        Params(*range(1, 21))
    with pytest.raises(ParameterError, match=r"\['m_B'\] given both by position and by name"):
        Params(20.0, m_B=30.0)
    assert Params(30.0).m_B == 30.0  # positional values still work, in field order


def test_checked_constructor_keeps_signature_and_pickles():
    import inspect
    import pickle
    assert list(inspect.signature(Params).parameters) == list(TABLE_I_ORDER)
    p = Params(k1=1500.0)
    assert pickle.loads(pickle.dumps(p)) == p


TABLE_I_ORDER = ("m_B", "I_G", "a", "b", "c", "e", "k1", "k2", "c1", "c2", "l1", "l2", "m1",
                 "m2", "U0", "wavelength", "v", "v_f", "g")


@pytest.mark.parametrize("name, bound, unit", [
    ("a", 1e3, "m"), ("I_G", 1e8, "kg m^2"), ("c", 1e3, "m"), ("c2", 1e8, "N s/m"),
    ("k1", 1e9, "N/m"), ("m_B", 1e6, "kg"), ("v", 1e3, "m/s"), ("wavelength", 1e6, "m")])
def test_each_field_has_a_physical_bound_naming_the_field(name, bound, unit):
    """Huge values used to be blamed on derived quantities (a=1e308: "izz of link 'vehicle'
    is nan in the URDF") or leak numpy overflow warnings (c=1e308)."""
    assert Params.bounds()[name] == bound
    u, b = re.escape(unit), re.escape(f"{bound:g}")
    with pytest.raises(ParameterError, match=rf"^{name} = 1e\+308 \[{u}\] is invalid: must "
                                             rf"be (<= |within \+-){b} {u}, the physical bound "
                                             r"of pinmm.Params"):
        Params(**{name: 1e308})
    just = {name: bound}
    if name == "a":
        just["b"] = 0.4
    assert getattr(Params(**just), name) == bound  # the bound itself is allowed
    with pytest.raises(ParameterError, match=f"^{name} = "):
        Params(**{name: math.nextafter(bound, math.inf)})


def test_a_signed_field_is_bounded_on_both_sides():
    assert Params(c=-1e3).c == -1e3
    with pytest.raises(ParameterError, match=r"c = -1001.0 \[m\] is invalid: must be within "
                                             r"\+-1000 m"):
        Params(c=-1001.0)


def test_every_default_lies_within_its_bound():
    p = Params()
    for name, bound in Params.bounds().items():
        assert abs(getattr(p, name)) < bound, name
