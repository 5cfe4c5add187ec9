"""Every rule that runs a step has one, and every registered step is a rule."""

import re

from tests.conftest import ROOT

from motorloop.steps import STEPS


def _rules_running_a_step() -> set[str]:
    rules = set()
    for path in (ROOT / "workflow" / "rules").glob("*.smk"):
        text = path.read_text()
        for match in re.finditer(r"^rule (\w+):\n(.*?)(?=^rule |\Z)", text, re.DOTALL | re.MULTILINE):
            if re.search(r"script:\s*\n\s*RUN_STEP\b", match.group(2)):
                rules.add(match.group(1))
    return rules


def test_the_registered_steps_are_exactly_the_rules_that_run_one():
    rules = _rules_running_a_step()
    assert len(rules) > 50  # the parse found the rule files
    assert set(STEPS) == rules
