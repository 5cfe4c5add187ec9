"""`snakemake --report`: every figure and table with its caption, and the time of every stage;
captions that docutils renders without a warning, and a front page whose text and rule graph
do not overlap."""

import base64
import io
import json
import logging
import math
import re
import shutil
import subprocess
import sys
import textwrap
from collections import defaultdict
from html import unescape
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import psutil
import pytest
from docutils.core import publish_parts
from jinja2 import Environment

from motorloop.steps import STEPS, run_step
from motorloop.steps.report import front_page_table, job_times, logged_times, stage_times
from tests.conftest import ROOT
from tests.workflow.conftest import snakemake

# docutils 0.22 deprecates the argument Snakemake's report passes, which these tests pass too
pytestmark = pytest.mark.filterwarnings(
    'ignore:Argument "writer_name" will be removed:PendingDeprecationWarning')

BENCHMARK_HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
STAGES = {"synthesize_nwb": "data", "preprocess_session": "neural", "train_model": "P1"}


def _benchmark(path, seconds, rss, cpu):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(BENCHMARK_HEADER
                    + f"{seconds}\t0:00:0{int(seconds)}\t{rss}\t1\t1\t1\t0\t0\t50\t{cpu}\n")


@pytest.fixture
def run_folders(tmp_path):
    """Benchmarks of two data jobs and one neural job, and the log of one cached training job."""
    bench, logs = tmp_path / "benchmarks", tmp_path / "logs"
    _benchmark(bench / "synthesize_nwb/C_co_1.tsv", 2.5, 100.0, 2.0)
    _benchmark(bench / "synthesize_nwb/M_co_1.tsv", 1.5, 300.0, 1.0)
    _benchmark(bench / "preprocess_session/C_co_1.tsv", 4.0, 200.0, 3.5)
    (logs / "train_model").mkdir(parents=True)
    (logs / "train_model/sr_dense.log").write_text(
        "2026-01-01 10:00:00,000 motorloop INFO batch 3/3 loss 1.2\n"
        "2026-01-01 10:00:07,000 motorloop INFO train_model finished in 7.25 s, "
        "CPU 13.50 s, peak RSS 812.4 MB\n")
    return bench, logs


def _old_log(logs):
    """The log of a cached training job written before run_step logged CPU time and memory."""
    (logs / "train_model/co_single.log").write_text(
        "2026-01-01 09:00:00,000 motorloop INFO train_model finished in 3.00 s\n")


def test_job_times_read_benchmarks_and_time_cached_rules_from_their_logs(run_folders):
    jobs, skipped = job_times(*run_folders, STAGES, timed_by_log=["train_model"])
    assert list(zip(jobs.stage, jobs.rule, jobs.job)) == [
        ("data", "synthesize_nwb", "C_co_1"), ("data", "synthesize_nwb", "M_co_1"),
        ("neural", "preprocess_session", "C_co_1"), ("P1", "train_model", "sr_dense")]
    assert jobs.wall_s.tolist() == [2.5, 1.5, 4.0, 7.25]
    assert jobs.cpu_s.tolist() == [2.0, 1.0, 3.5, 13.5]
    assert jobs.max_rss_mb.tolist() == [100.0, 300.0, 200.0, 812.4]
    assert jobs.timed_by.tolist() == ["benchmark"] * 3 + ["log"]
    assert sum(skipped.values()) == 0


def test_a_log_from_before_cpu_and_memory_were_logged_still_gives_its_wall_time(run_folders):
    bench, logs = run_folders
    _old_log(logs)
    jobs, skipped = job_times(bench, logs, STAGES, timed_by_log=["train_model"])
    old = jobs.set_index("job").loc["co_single"]
    assert old.wall_s == 3.0 and old.timed_by == "log"
    assert math.isnan(old.cpu_s) and math.isnan(old.max_rss_mb)
    assert sum(skipped.values()) == 0


def test_stage_times_sum_jobs_per_stage_in_workflow_order_with_a_total(run_folders):
    jobs, _ = job_times(*run_folders, STAGES, timed_by_log=["train_model"])
    table = stage_times(jobs).set_index("stage")
    assert list(table.index) == ["data", "neural", "P1", "all stages"]
    assert table.loc["data", "jobs"] == 2 and table.loc["data", "wall_s"] == 4.0
    assert table.loc["data", "cpu_s"] == 3.0 and table.loc["data", "max_rss_mb"] == 300.0
    assert table.loc["data", "longest_job"] == "synthesize_nwb/C_co_1"
    assert table.loc["P1", "timed_by_log"] == 1
    assert table.loc["all stages", "wall_s"] == 15.25 and table.loc["all stages", "jobs"] == 4
    # the cached job's CPU time and memory, from its log, count in its stage and the total
    assert table.loc["P1", "cpu_s"] == 13.5 and table.loc["P1", "max_rss_mb"] == 812.4
    assert table.loc["all stages", "cpu_s"] == 20.0
    assert table.loc["all stages", "max_rss_mb"] == 812.4


def test_a_stage_sums_the_cpu_time_it_has_and_leaves_out_old_logs_without_one(run_folders):
    bench, logs = run_folders
    _old_log(logs)
    jobs, _ = job_times(bench, logs, STAGES, timed_by_log=["train_model"])
    p1 = stage_times(jobs).set_index("stage").loc["P1"]
    assert p1.jobs == 2 and p1.wall_s == 10.25 and p1.timed_by_log == 2
    assert p1.cpu_s == 13.5


def test_files_the_summary_cannot_use_are_counted_not_silently_dropped(run_folders):
    bench, logs = run_folders
    _benchmark(bench / "a_removed_rule/x.tsv", 1.0, 1.0, 1.0)
    (logs / "train_model/co_single.log").write_text("2026-01-01 10:00:00,000 started\n")
    jobs, skipped = job_times(bench, logs, STAGES, timed_by_log=["train_model"])
    assert len(jobs) == 4
    assert skipped == {"rule not in the workflow": 1, "log without a finished line": 1}


def test_the_front_page_table_writes_the_stage_times_for_readers(run_folders):
    bench, logs = run_folders
    (logs / "train_model/co_multi.log").write_text(
        "train_model finished in 12345.6 s, CPU 24000.4 s, peak RSS 1536.0 MB\n")
    (logs / "simulate_activity").mkdir()  # a stage whose only job has an old log
    (logs / "simulate_activity/co_single.log").write_text(
        "simulate_activity finished in 59.96 s\n")
    stages = stage_times(job_times(bench, logs, {**STAGES, "simulate_activity": "activity"},
                                   timed_by_log=["train_model", "simulate_activity"])[0])
    front = front_page_table(stages).set_index("stage")
    assert list(front.columns) == ["jobs", "wall time", "CPU time", "peak memory"]
    assert front.index.tolist() == ["data", "neural", "P1", "activity", "all stages"]
    assert front.jobs.tolist() == stages.jobs.tolist()
    assert front.loc["data"].tolist()[1:] == ["4.0 s", "3.0 s", "300 MB"]
    assert front.loc["P1"].tolist()[1:] == ["3 h 25 min", "6 h 40 min", "1.5 GB"]
    assert front.loc["activity"].tolist()[1:] == ["1 min 0 s", "", ""]


# --------------------------------------------------------------------------------------------
# run_step's last log line


BUSY = textwrap.dedent("""
    import time
    start = time.process_time()
    while time.process_time() - start < 0.5:
        pass
""")  # half a second of CPU time


def _step_in_this_process(inputs, outputs, params):
    exec(BUSY)


def _step_in_a_child(inputs, outputs, params):
    """A step whose CPU time is spent by a child process, as a step that shells out."""
    subprocess.run([sys.executable, "-c", BUSY], check=True)


@pytest.mark.parametrize("step", [_step_in_this_process, _step_in_a_child],
                         ids=["own process", "child process"])
def test_run_steps_last_line_gives_the_summary_cpu_time_and_peak_memory(step, tmp_path,
                                                                         monkeypatch):
    monkeypatch.setitem(STEPS, "burn_cpu", step)
    log = tmp_path / "burn_cpu.log"
    smk = SimpleNamespace(rule="burn_cpu", input=[], output=[], params={}, threads=1,
                          log=[str(log)])
    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    try:
        run_step(smk)
    finally:  # run_step points the root logger at the rule's log; give pytest its own back
        for handler in root.handlers:
            handler.close()
        root.handlers[:], root.level = handlers, level
    times = logged_times(log, "burn_cpu")
    assert times is not None, log.read_text()
    assert times["cpu_s"] >= 0.5
    if step is not _step_in_a_child:  # one thread: no more CPU than wall time
        assert times["cpu_s"] <= times["wall_s"] + 0.05
    # MiB, as Snakemake's benchmarks: at least what this process holds now, at most the machine
    rss_now = psutil.Process().memory_info().rss / 2**20
    assert rss_now * 0.9 <= times["max_rss_mb"] <= psutil.virtual_memory().total / 2**20


# --------------------------------------------------------------------------------------------
# the captions and the front page, rendered as `snakemake --report` renders them, without a run

# the link targets that snakemake.report.auto_report (Snakemake 9) appends to every caption and
# to the front page before Jinja; the workflow test below checks that captions rendered here
# equal the report's
RST_LINKS = textwrap.dedent("""

    .. _Workflow: javascript:show_panel('workflow')
    .. _Statistics: javascript:show_panel('statistics')
    {% for cat, catresults in categories|dictsort %}
    .. _{{ cat.name }}: javascript:app.showCategory('{{ cat.name|urlencode }}')
    {% endfor %}
    {% for res in files %}
    .. _{{ res.target }}: javascript:app.showResultInfo('{{ res.path|urlencode }}')
    {% endfor %}
    """)
# Snakemake's Jinja environment for captions: a tag alone on a line leaves no blank line, and
# the indentation before a tag is dropped (which is how a loop at the start of an indented list
# line ends the list)
JINJA = Environment(trim_blocks=True, lstrip_blocks=True)
PROFILES = {"tiny": [ROOT / "profiles/tiny.yaml"], "default": [],
            "paper": [ROOT / "profiles/paper.yaml"]}
# what docutils writes into the HTML for a problem it found
SYSTEM_MESSAGE = re.compile(r'class="system-message|class="problematic|'
                            r"System Message: (INFO/1|WARNING/2|ERROR/3|SEVERE/4)")


def _render_rst(text: str) -> tuple[str, str]:
    """The HTML body docutils makes of ``text`` (as the report does), and its messages."""
    messages = io.StringIO()
    body = publish_parts(text, writer_name="html",
                         settings_overrides={"warning_stream": messages})["body"]
    return body, messages.getvalue()


def _report_outputs(workdir: Path, configfiles: list[Path]):
    """Every output marked for the report in the workflow's DAG on ``configfiles``, rendered
    through Jinja as `snakemake --report` does, and the front page.

    Returns
    -------
    captions, front, stage_of_rule
        ``{output: (caption file, rst)}``, ``(front page file, rst)`` and the run summary's
        stage of every rule.
    """
    from snakemake.api import SnakemakeApi
    from snakemake.io import get_flag_value, is_flagged
    from snakemake.report import Category
    from snakemake.script import Snakemake
    from snakemake.settings.enums import Quietness
    from snakemake.settings.types import (ConfigSettings, DAGSettings, OutputSettings,
                                          ResourceSettings)

    with SnakemakeApi(OutputSettings(quiet={Quietness.ALL})) as api:
        workflow_api = api.workflow(ResourceSettings(cores=1),
                                    ConfigSettings(configfiles=configfiles),
                                    snakefile=ROOT / "Snakefile", workdir=workdir)
        workflow_api.dag(DAGSettings())
        workflow = workflow_api._workflow
        # what snakemake --report does before it renders (Workflow.create_report), without
        # a lock: nothing runs
        workflow._prepare_dag(forceall=False, ignore_incomplete=True, lock_warn_only=True,
                              nolock=True)
        workflow._build_dag()
        marked = [(job, f, get_flag_value(f, "report")) for job in workflow.dag.jobs
                  for f in job.output if is_flagged(f, "report")]
        categories, files = defaultdict(lambda: defaultdict(list)), {}
        for job, f, report in marked:
            result = SimpleNamespace(name=Path(f).name, target=Path(f).name, path=Path(f))
            categories[Category(report.category)][Category(report.subcategory)].append(result)
            files.setdefault(result.target, result)  # one link per file name, as the report
        captions = {}
        for job, f, report in marked:
            smk = Snakemake(job.input, job.output, job.params, job.wildcards, job.threads,
                            job.resources, job.log, job.rule.module_globals["config"],
                            job.rule.name, None)
            text = workflow.sourcecache.open(report.caption).read() + RST_LINKS
            captions[str(f)] = (Path(report.caption.get_path_or_uri(secret_free=True)).resolve(),
                                JINJA.from_string(text).render(snakemake=smk,
                                                               categories=categories,
                                                               files=list(files.values())))
        front_text = workflow.sourcecache.open(workflow.report_text).read() + RST_LINKS
        front = (Path(workflow.report_text.get_path_or_uri(secret_free=True)).resolve(),
                 JINJA.from_string(front_text).render(
                     snakemake=SimpleNamespace(config=workflow.config), categories=categories,
                     files=list(files.values())))
        stage_of_rule = dict(marked[0][0].rule.module_globals["STAGE_OF_RULE"])
    return captions, front, stage_of_rule


def _write_widest_front_page_table(stage_of_rule: dict[str, str], path: Path) -> None:
    """The front page's stage table of the workflow's stages with numbers as wide as a
    paper-scale run's: every job 2.8 hours on 2 cores, 100 GB."""
    jobs = pd.DataFrame([{"stage": stage, "rule": rule, "job": "a_job", "wall_s": 9999.99,
                          "cpu_s": 19999.99, "max_rss_mb": 99999.99, "timed_by": "log"}
                         for rule, stage in stage_of_rule.items()])
    path.parent.mkdir(parents=True, exist_ok=True)
    front_page_table(stage_times(jobs)).to_csv(path, index=False)


@pytest.fixture(scope="module", params=list(PROFILES))
def rendered(request, tmp_path_factory):
    """The captions and front page of the report on each profile, in an empty working folder
    (the default profile's checkpoints are read from ``workflow/``, as in the checkout) with a
    front-page stage table."""
    workdir = tmp_path_factory.mktemp(f"captions_{request.param}")
    (workdir / "workflow").symlink_to(ROOT / "workflow")
    captions, front, stage_of_rule = _report_outputs(workdir, PROFILES[request.param])
    _write_widest_front_page_table(stage_of_rule, workdir / "results/report/stage_times_front.csv")
    _write_included_results(workdir)
    return workdir, captions, front


def _write_included_results(workdir: Path) -> None:
    """The results a caption includes (``.. include::`` from the working folder), as the run
    writes them: the delay experiment's sentences on whether each controller solved the task,
    one solved and one not, made by the step's own function."""
    from motorloop.io.artifacts import write_text
    from motorloop.musim.evaluations import solved_sentence

    rows = [("musim_delay", False, 0.25), ("musim", True, 0.875)]
    write_text(workdir / "results/p2_musim/tables/delay_solved.rst", "".join(
        "- " + solved_sentence(name, {"solved": solved, "eval_last_k": 8, "eval_n": 16,
                                      "eval_below_hold_still": below, "eval_mse_kept": 36.9,
                                      "eval_mse_median": 94.6, "eval_mse_last_k": 80.0,
                                      "kept_round": 2000}, 31.5) + "\n"
        for name, solved, below in rows))


def test_every_caption_renders_without_a_docutils_message(rendered, monkeypatch):
    workdir, captions, _ = rendered
    monkeypatch.chdir(workdir)  # captions include results from the working folder
    problems = {output: messages for output, (_, rst) in captions.items()
                for messages in [_render_rst(rst)[1]] if messages}
    assert not problems, "\n".join(f"{out}:\n{msg}" for out, msg in problems.items())


def test_the_delay_caption_says_whether_each_controller_solved_the_task(rendered, monkeypatch):
    workdir, captions, _ = rendered
    monkeypatch.chdir(workdir)
    body, _ = _render_rst(captions["results/p2_musim/tables/delay.csv"][1])
    text = re.sub(r"<[^>]+>", "", unescape(body))
    assert "Did each controller solve the task?" in text
    assert re.search(r"musim_delay: no: its MSE on the training speeds was below holding still "
                     r"\(31.5 cm²\) in 2 of its last 8 evaluations", text), text
    assert "musim: yes: " in text


def test_the_front_page_renders_without_a_docutils_message_and_shows_the_stage_table(
        rendered, monkeypatch):
    workdir, _, (_, rst) = rendered
    monkeypatch.chdir(workdir)  # the report reads the table's :file: from the working folder
    body, messages = _render_rst(rst)
    assert not messages, messages
    assert '<th class="head">peak memory</th>' in body
    assert "<td>all stages</td>" in body


def test_the_rendering_covers_every_caption_file(rendered):
    _, captions, (front, _) = rendered
    used = {path for path, _ in captions.values()} | {front}
    assert used == {p.resolve() for p in (ROOT / "workflow/report").glob("*.rst")}


def test_the_rendering_finds_what_broke_the_p2_captions():
    """An indented list line starting with a Jinja loop loses its indentation under
    Snakemake's Jinja settings, and docutils reports the list ended without a blank line: the
    warnings the report showed in the P2 neural-fit and reaching captions."""
    template = ("- ``lra_r2``: ridge regression; the baselines\n"
                "  {% for name in names %}``{{ name }}``{{ \", \" if not loop.last }}"
                "{% endfor %}.\n  More of the item.\n- ``cca_r2``: CCA.\n")
    _, messages = _render_rst(JINJA.from_string(template).render(names=["emg", "kinematics"]))
    assert "(WARNING/2) Bullet list ends without a blank line" in messages


# --------------------------------------------------------------------------------------------
# the front page's layout in a browser: its text beside the rule graph, not under it

CHROMIUM = next(filter(None, map(shutil.which, ("chromium", "chromium-browser",
                                                "google-chrome"))), None)
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="needs chromium (headless)")
# measures the front page once the rule graph is drawn: the rectangles of the menu, the text
# and the graph, and the elements of the text that reach into the graph or under the menu
LAYOUT_PROBE = """
<script>
function motorloopLayout(tries) {
  const text = document.querySelector("#app .prose");
  const graph = document.querySelector("#rulegraph canvas, #rulegraph svg");
  const menu = document.querySelector("#app nav");
  if (!(text && graph && menu) && tries > 0) {
    setTimeout(() => motorloopLayout(tries - 1), 100);
    return;
  }
  const rect = el => el && el.getBoundingClientRect().toJSON();
  const meets = (r, box) => r.width > 0 && r.height > 0 && r.right > box.left
    && r.left < box.right && r.bottom > box.top && r.top < box.bottom;
  const reaching = box => !(text && box) ? [] : [...text.querySelectorAll("*")]
    .filter(el => meets(el.getBoundingClientRect(), box))
    .map(el => el.tagName + ": " + el.textContent.slice(0, 40));
  const out = document.createElement("pre");
  out.id = "motorloop-layout";
  out.textContent = JSON.stringify({
    window: window.innerWidth, menu: rect(menu), text: rect(text), graph: rect(graph),
    tables: text ? text.querySelectorAll("table").length : 0,
    under_graph: reaching(rect(graph)), under_menu: reaching(rect(menu))});
  document.body.appendChild(out);
}
window.addEventListener("load", () => motorloopLayout(50));
</script>
"""


def _front_page_layout(report: Path, width: int, tmp_path: Path) -> dict:
    """Where the front page's text and rule graph are in headless chromium at ``width`` px."""
    page = report.read_text()
    end = page.rindex("</body>")
    probed = tmp_path / f"probed_{width}.html"
    probed.write_text(page[:end] + LAYOUT_PROBE + page[end:])
    # --no-sandbox: chromium refuses to start its sandbox as root (containers, CI)
    result = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                             f"--window-size={width},1100", "--virtual-time-budget=10000",
                             "--dump-dom", probed.as_uri()],
                            capture_output=True, text=True, timeout=120)
    match = re.search(r'<pre id="motorloop-layout">(.*?)</pre>', result.stdout, re.DOTALL)
    assert match, f"chromium printed no layout:\n{result.stderr[-2000:]}"
    return json.loads(unescape(match[1]))


def _assert_nothing_overlaps(layout: dict, width: int) -> None:
    """The front page's text, stage table included, lies between the menu and the rule graph,
    and the graph within the window."""
    assert layout["text"] and layout["graph"] and layout["menu"], (
        f"{width} px: front page not found: {layout}")
    assert layout["tables"] == 1, layout  # the stage table is on the front page
    assert not layout["under_graph"], f"{width} px: text under the rule graph: {layout}"
    assert not layout["under_menu"], f"{width} px: text under the menu: {layout}"
    assert layout["menu"]["right"] <= layout["text"]["left"], layout
    assert layout["text"]["right"] <= layout["graph"]["left"], layout
    assert layout["graph"]["right"] <= layout["window"], f"{width} px: graph cut off: {layout}"


@pytest.fixture(scope="module")
def placeholder_report(tmp_path_factory):
    """`snakemake --report` on a working folder that holds a placeholder for every result and
    a front-page stage table with the longest stage names and paper-scale numbers: the front
    page as any run has it, without running the workflow."""
    workdir = tmp_path_factory.mktemp("placeholder_run")
    captions, _, stage_of_rule = _report_outputs(workdir, PROFILES["tiny"])
    for output in captions:
        path = workdir / output
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("placeholder\n")
    _write_widest_front_page_table(stage_of_rule, workdir / "results/report/stage_times_front.csv")
    report = workdir / "report.html"
    snakemake(ROOT, workdir, "--report", str(report))
    return report


@needs_chromium
@pytest.mark.parametrize("width", [1400, 1920])
def test_the_front_pages_text_and_stage_table_stay_beside_the_rule_graph(placeholder_report,
                                                                         width, tmp_path):
    _assert_nothing_overlaps(_front_page_layout(placeholder_report, width, tmp_path), width)


# --------------------------------------------------------------------------------------------
# the report of the tiny run


def _script_json(html: str, script_id: str, name: str):
    """The JSON that the report's ``<script id=...>`` block assigns to ``name``."""
    match = re.search(rf'<script id="{script_id}">\s*var {name} = (.*?);\n\s*</script>', html,
                      re.DOTALL)
    assert match, f"no {name} in the report"
    return json.loads(match[1])


@pytest.fixture(scope="module")
def report(repo_copy, tiny_run):
    """The results and the front page of `snakemake --report` on the tiny run."""
    path = tiny_run / "results/report.html"
    snakemake(repo_copy, tiny_run, "--report", str(path))
    html = path.read_text()
    return (_script_json(html, "results", "results"),
            _script_json(html, "workflow-desc", "workflow_desc"))


@pytest.fixture(scope="module")
def report_html(report, tiny_run) -> Path:
    """The HTML file of the tiny run's report."""
    return tiny_run / "results/report.html"


def _figures_and_tables(workdir) -> set[str]:
    """Every figure and table of the run: the PNGs of figures/, the CSVs of tables/, and the
    tables the analyses write elsewhere (jPCA, session pairs) and the run summary (less the
    front page's part of the stage table, which is no result of its own)."""
    results = workdir / "results"
    paths = {*results.glob("*/figures/*.png"), *results.glob("*/tables/*.csv"),
             *results.glob("neural/analysis/*.csv"), *results.glob("report/*.csv"),
             *results.glob("cross_paradigm/*.csv"), *results.glob("cross_paradigm/*.png")}
    paths.discard(results / "report/stage_times_front.csv")
    return {str(p.relative_to(workdir)) for p in paths}


@pytest.mark.workflow
def test_the_report_embeds_every_figure_and_table_of_the_run(report, tiny_run):
    results, _ = report
    expected = _figures_and_tables(tiny_run)
    # the results contract of DESIGN.md, so that an empty glob cannot pass
    assert {"results/p1_pretrain/figures/fig3.png", "results/p1_pretrain/tables/table4.csv",
            "results/p3_dtdm/figures/fig1.png", "results/p3_dtdm/tables/robot.csv",
            "results/neural/figures/pca_trajectories.png",
            "results/report/stage_times.csv"} <= expected
    assert set(results) == expected
    for path, result in results.items():
        data = base64.b64decode(result["data_uri"].split(",", 1)[1])
        assert data == (tiny_run / path).read_bytes(), path


@pytest.mark.workflow
def test_every_result_has_a_caption_with_its_settings_and_profile(report):
    results, _ = report
    for path, result in results.items():
        text = re.sub(r"<[^>]+>", "", result["caption"])
        assert "Profile" in text or "profile" in text, path
        assert "tiny" in text, path
        figure = re.fullmatch(r"results/p[13]_\w+/figures/fig(\d)\.png", path)
        if figure:  # each paper figure's caption names it, not a generic text
            assert f"Figure {figure[1]} of" in text, path
    fig5 = re.sub(r"<[^>]+>", "", results["results/p1_pretrain/figures/fig5.png"]["caption"])
    assert "10, 20, 30 units" in fig5  # profiles/tiny.yaml: sizes [10, 20, 30], n_units 20
    robot = re.sub(r"<[^>]+>", "", results["results/p3_dtdm/tables/robot.csv"]["caption"])
    assert "MPC with 100 sequences of 15 steps" in robot  # tiny n_candidates, default horizon


@pytest.mark.workflow
def test_no_caption_and_not_the_front_page_shows_a_docutils_message(report):
    results, front = report
    shown = {path: result["caption"] for path, result in results.items()} | {"front": front}
    problems = {path: SYSTEM_MESSAGE.search(html)[0] for path, html in shown.items()
                if SYSTEM_MESSAGE.search(html)}
    assert not problems, problems


@pytest.mark.workflow
def test_the_captions_rendered_without_a_run_are_the_reports(report, tmp_path, tiny_run,
                                                            monkeypatch):
    """The unit tests above render the captions as `snakemake --report` does."""
    results, _ = report
    captions, _, _ = _report_outputs(tmp_path, PROFILES["tiny"])
    assert set(captions) == set(results)
    monkeypatch.chdir(tiny_run)  # what the captions include is the run's
    for path, (_, rst) in captions.items():
        assert _render_rst(rst)[0] == results[path]["caption"], path


@needs_chromium
@pytest.mark.workflow
@pytest.mark.parametrize("width", [1400, 1920])
def test_nothing_overlaps_on_the_front_page_of_the_tiny_runs_report(report_html, width,
                                                                   tmp_path):
    _assert_nothing_overlaps(_front_page_layout(report_html, width, tmp_path), width)


@pytest.mark.workflow
def test_the_front_page_lists_the_results_and_the_time_of_every_stage(report, tiny_run):
    results, front = report
    text = re.sub(r"<[^>]+>", "", front)
    assert "Profile: tiny." in text
    for path in results:
        assert path.rsplit("/", 1)[1] in text, path
    stages = pd.read_csv(tiny_run / "results/report/stage_times.csv")
    assert stages.stage.iloc[-1] == "all stages"
    for stage in stages.stage:
        assert f"<td>{stage}</td>" in front, stage


@pytest.mark.workflow
def test_the_run_summary_times_every_job_that_ran(tiny_run):
    logs = tiny_run / "results/logs"
    ran = {(p.parent.name, p.stem) for p in logs.glob("*/*.log")
           if p.parent.name != "summarise_benchmarks"}
    jobs = pd.read_csv(tiny_run / "results/report/job_times.csv")
    assert set(zip(jobs.rule, jobs.job)) == ran
    assert (jobs.wall_s > 0).all()
    # the rules with a `cache:` directive (Snakemake forbids them a benchmark)
    rules = "".join(p.read_text() for p in (ROOT / "workflow/rules").glob("*.smk"))
    cached = {name for name, body in re.findall(r"^rule (\w+):\n((?:[ \t].*\n|\n)*)", rules,
                                                 flags=re.MULTILINE)
              if re.search(r"^    cache:", body, flags=re.MULTILINE)}
    assert {"train_group", "train_musim", "run_robot_adaptation"} <= cached
    assert set(jobs.rule[jobs.timed_by == "log"]) == cached
    # the jobs timed from their logs have CPU time and memory too (a benchmark may have none:
    # Snakemake does not sample a job shorter than its interval)
    logged = jobs[jobs.timed_by == "log"]
    assert (logged.cpu_s > 0).all() and (logged.max_rss_mb > 0).all()
    stages = pd.read_csv(tiny_run / "results/report/stage_times.csv").set_index("stage")
    assert stages.loc["all stages", "jobs"] == len(jobs)
    assert stages.loc["all stages", "wall_s"] == pytest.approx(jobs.wall_s.sum(), abs=0.05)
    assert stages.loc["all stages", "cpu_s"] == pytest.approx(jobs.cpu_s.sum(), abs=0.05)
