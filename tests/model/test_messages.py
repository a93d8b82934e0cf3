"""Messages that say what is wrong: values that once reached an
importer as a bare LinAlgError or ZeroDivisionError, and an initial state that cannot exist
named by its likely cause."""
import pytest

from crane import CraneModel, ParameterError, Parameters


@pytest.mark.parametrize("changes, name", [
    ({"girder.L": 1.05e9}, "girder.L"), ({"rope1.EA": 1e-300}, "rope1.EA"),
    ({"rope1.l": 1e300}, "rope1.l"), ({"cargo.d": 1e-300}, "cargo.d"),
    ({"girder.EIw": 100.0}, "girder.EIw"),
])
def test_extreme_values_name_the_parameter(changes, name):
    with pytest.raises(ParameterError) as info:
        CraneModel(Parameters.from_fmi(changes))
    assert info.value.name == name and name in str(info.value)


@pytest.mark.parametrize("changes, name, words", [
    ({"rope2.l": 98.3}, "rope2.l", ["at least 94 m apart", "rope2.l = 98.3 m"]),
    ({"init.thetaY2": 0.9}, "init.thetaY2", ["init.thetaY2 = 0.9"]),
    ({"cargo.d": 0.01}, "cargo.d", ["more than cargo.d = 0.01 m"]),
])
def test_impossible_initial_state_names_its_likely_cause(changes, name, words):
    with pytest.raises(ParameterError) as info:
        CraneModel(Parameters.from_fmi(changes))
    assert info.value.name == name, str(info.value)
    for w in words:
        assert w in str(info.value), str(info.value)
