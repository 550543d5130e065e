"""The batched kernel from Python: chosen by measurement (or named), shown by kernel()."""

import pytest

import kirchhoff


def test_kernel_is_a_candidate_and_can_be_named_again():
    k = kirchhoff.kernel()
    assert k["name"] in k["candidates"]
    assert k["choice"] in {"measured", "override", "only"}
    if k["choice"] == "measured":
        assert set(k["timings"]) == set(k["candidates"])
        assert all(t > 0 for t in k["timings"].values())
    # naming the kernel in use again is allowed (after the first batched call)
    kirchhoff.set_kernel(k["name"])


def test_set_kernel_refuses_unknown_names_with_the_allowed_ones():
    with pytest.raises(ValueError) as e:
        kirchhoff.set_kernel("avx3")
    assert "avx3" in str(e.value)
    for name in kirchhoff.kernel()["candidates"]:
        assert name in str(e.value)
