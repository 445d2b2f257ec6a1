"""URDFs that load into nonsense: limits beyond MAX_MAGNITUDE (a neutral value of inf, a
raw OverflowError from sampling) and elements with absurd attribute counts (Pinocchio's
XML reading is quadratic in them: 100,000 attributes took 30 s)."""

from __future__ import annotations

import pytest

from kinechain import URDFError, load
from kinechain.urdf.xml_nodes import MAX_XML_ATTRIBUTES

ARM = (
    '<robot name="r"><link name="a"/><link name="b"/>'
    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
    '<limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/></joint></robot>'
)


@pytest.mark.parametrize("lo, hi", [("-1e308", "1e308"), ("1e308", "1e308"), ("0", "2e100")])
def test_limits_beyond_max_magnitude_are_refused(lo, hi):
    with pytest.raises(URDFError, match=r'joint "j": <limit .* is beyond MAX_MAGNITUDE = 1e\+100'):
        load(ARM.format(lo=lo, hi=hi))
    assert load(ARM.format(lo="-1e99", hi="1e99")).dof == 1  # large but computable


def test_an_element_with_too_many_attributes_is_refused():
    attrs = " ".join(f'a{i}="1"' for i in range(MAX_XML_ATTRIBUTES + 1))
    with pytest.raises(
        URDFError, match=rf"<link> has {MAX_XML_ATTRIBUTES + 2} attributes"
    ):  # + name
        load(f'<robot name="r"><link name="a" {attrs}/></robot>')
