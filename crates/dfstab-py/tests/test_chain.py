"""Chains of elements from Python (issue 24 item 1): ``Loop(plant, [RateLimit(1), Saturation(1)])``.
A list of one element is that element (same results, bit for bit); a longer chain's linear
stability closes the loop through the product of its stages' linearisations; bad chains and the
analyses that do not take a longer chain yet are refused with a ``ValueError`` naming
``nonlinearity``."""

from __future__ import annotations

import math

import pytest

import dfstab

PLANT = ([1.0], [1.0, 1.0, 0.0])  # 1/(s (s + 1))
PLANT3 = ([1.0], [1.0, 3.0, 2.0, 0.0])  # 1/(s (s + 1) (s + 2))


def test_a_list_of_one_is_the_element() -> None:
    one = dfstab.Loop(PLANT3, dfstab.Saturation(limit=1.0), gain=8.0)
    chain = dfstab.Loop(PLANT3, [dfstab.Saturation(limit=1.0)], gain=8.0)
    assert one.element == chain.element
    a, b = one.limit_cycles().to_dict(), chain.limit_cycles().to_dict()
    assert a == b


def test_a_chains_linear_stability_is_rouths() -> None:
    # rate limit > saturation of slope 2 around K/(s (s + 1) (s + 2)): s^3 + 3 s^2 + 2 s + 2 K is
    # stable iff 3 * 2 > 2 K, K < 3, the roots crossing at w = sqrt(2).
    loop = dfstab.Loop(PLANT3, [dfstab.RateLimit(1.0), dfstab.Saturation(limit=1.0, slope=2.0)], gain=1.0)
    assert [e["kind"] for e in loop.element] == ["rate-limit", "static"]
    g = loop.linear_stability().to_dict()
    assert len(g["stable"]) == 1
    assert abs(g["stable"][0][1] - 3.0) < 1e-9
    assert abs(g["crossings"][0]["a1"] - 3.0) < 1e-9
    assert abs(g["crossings"][0]["w"] - math.sqrt(2.0)) < 1e-9


def test_bad_chains_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="nonlinearity"):
        dfstab.Loop(PLANT, [])
    with pytest.raises(TypeError, match=r"nonlinearity\[1\]"):
        dfstab.Loop(PLANT, [dfstab.RateLimit(1.0), "saturation"])  # type: ignore[list-item]
    loop = dfstab.Loop(PLANT, [dfstab.RateLimit(1.0), dfstab.Saturation(limit=1.0)], gain=2.0)
    with pytest.raises(ValueError, match="single element"):
        loop.limit_cycles()
    with pytest.raises(ValueError, match="single element"):
        loop.simulate()
