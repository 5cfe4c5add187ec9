"""Every rule's code version is derived from its step (common.smk's code_version), never listed."""

import re

from tests.conftest import ROOT

RULE = re.compile(r"^rule (\w+):\n(.*?)(?=^\S|\Z)", re.DOTALL | re.MULTILINE)


def _rules() -> dict[str, str]:
    rules = {}
    for path in (ROOT / "workflow" / "rules").glob("*.smk"):
        rules.update((m.group(1), m.group(2)) for m in RULE.finditer(path.read_text()))
    return rules


def test_every_rule_that_runs_a_step_carries_its_own_code_version():
    rules = {name: body for name, body in _rules().items()
             if re.search(r"script:\s*\n\s*RUN_STEP\b", body)}
    assert len(rules) > 50  # the parse found the rule files
    for name, body in rules.items():
        assert re.findall(r"\bcode=(.*)", body) == [f'code_version("{name}"),'], name


def test_no_rule_file_lists_package_modules():
    for path in (ROOT / "workflow" / "rules").glob("*.smk"):
        text = path.read_text()
        assert not re.search(r"^\w+_CODE\b", text, re.MULTILINE), path.name
        # the only Python file a rule file names is the script every rule runs
        assert set(re.findall(r"[\w/.]+\.py\b", text)) <= {"../scripts/run_step.py"}, path.name
