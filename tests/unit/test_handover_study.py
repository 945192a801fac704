"""The hand-over study's variants: one remedy, both, or neither; bad ones refused."""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType

import pytest

pytest.importorskip("mujoco")  # the study builds both MuJoCo backends

pytestmark = pytest.mark.sim


def test_variants_name_their_remedies(load_script: Callable[[str], ModuleType]) -> None:
    study = load_script("handover_study")
    assert study.parse_variant("none") == ("neither (unlimited)", None, 0.0)
    assert study.parse_variant("speed=0.15") == ("speed 150 mm/s", 0.15, 0.0)
    assert study.parse_variant("blend=0.3") == ("blend 0.3 s", None, 0.3)
    assert study.parse_variant("speed=0.15+blend=0.3") == (
        "speed 150 mm/s + blend 0.3 s",
        0.15,
        0.3,
    )


@pytest.mark.parametrize(
    "bad", ["fast", "speed=0", "speed=-1", "blend=-0.1", "speed=x", "speed=0.1+speed=0.2", ""]
)
def test_a_bad_variant_is_refused(load_script: Callable[[str], ModuleType], bad: str) -> None:
    study = load_script("handover_study")
    with pytest.raises(SystemExit, match="bad variant"):
        study.parse_variant(bad)
