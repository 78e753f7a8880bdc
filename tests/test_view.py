"""`cotransport view`: the page is self-contained, and in a real browser (headless Chromium
through Playwright, the system's Chromium) it shows what the trace says.

The run is sim1 cut to 17 cycles: the boxes are found and the displacing starts, so the
matrix holds search, displace and handle instances. Screenshots go to the test's temporary
folder, or to $COTRANSPORT_SCREENSHOTS when set (to look at them).
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
from pathlib import Path
from typing import Any

import pytest

from cotransport import cli, naming
from cotransport.trace import Trace
from cotransport.trace_light import LIGHT_FORMAT
from cotransport.viz.viewer import view_html
from tests.helpers.tracegen import write_trace

ROOT = Path(__file__).resolve().parents[1]
CYCLES = 17


def _chromium() -> str:
    """The system's Chromium (CI installs it with apt-get; Playwright downloads nothing)."""
    for name in (os.environ.get("CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if name and (path := shutil.which(name)):
            return path
    pytest.fail("no Chromium found: apt-get install -y chromium (or set CHROMIUM to one)")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("view")
    text = (ROOT / "scenarios" / "sim1.yaml").read_text()
    scenario = tmp / "sim1-short.yaml"
    scenario.write_text(re.sub(r"(?m)^duration: .*$", f"duration: {CYCLES * 3}", text))
    out = tmp / "run"
    # Cut short: the run ends on its time limit (exit 1), as the viewer should show.
    assert cli.main(["run", str(scenario), "--out", str(out), "--no-plots", "--quiet"]) == 1
    assert json.loads((out / "summary.json").read_text())["status"] == "timeout"
    assert cli.main(["view", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def browser() -> Any:
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=_chromium())
        yield browser
        browser.close()


def _shots_dir(tmp_path: Path) -> Path:
    folder = Path(os.environ.get("COTRANSPORT_SCREENSHOTS") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


class Page:
    """A page of the viewer with its console errors and any network request it made."""

    def __init__(self, browser: Any, path: Path) -> None:
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page = browser.new_page(viewport={"width": 1500, "height": 950})
        self.page.on("console",
                     lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))

        def route(r: Any) -> None:
            if not r.request.url.startswith("file:"):
                self.requests.append(r.request.url)
                r.abort()
            else:
                r.continue_()

        self.page.route("**/*", route)
        self.page.goto(path.as_uri())

    def text(self, selector: str) -> str:
        return str(self.page.locator(selector).inner_text()).strip()


def _frames(trace: Trace) -> list[tuple[int, float]]:
    """The page's timeline, worked out from the trace: a frame per pose sample."""
    lines = [r.to_dict() for r in trace.records]
    out: list[tuple[int, float]] = []
    for k, rec in enumerate(lines):
        motion = rec["truth"].get("motion")
        last = k == len(trace.records) - 1
        span = (lines[k + 1]["t"] - rec["t"]) if not last else \
            ((len(motion["objects"][0]) - 1) * motion["dt"] if motion else 0.0)
        n = max(1, round(span / motion["dt"])) if motion else 1
        out += [(k, j * span / n) for j in range(n)]
        if last and motion and span > 0:
            out.append((k, span))
    return out


def _check_cycle(page: Page, rec: dict[str, Any]) -> None:
    """The panels show record `rec` of the trace."""
    assert page.text("#cycle") == str(rec["cycle"])
    assert page.text("#status") == rec["objects"][0]["status"]
    # The scenario's obstacle names after the planner's ids (`truth_id`).
    names = {ob["id"]: ob["truth_id"] for ob in rec["known_obstacles"] if ob.get("truth_id")}
    assert naming.in_text(rec["objects"][0]["why"], names) in page.text("#why")
    assert page.text("#objective") == f"{rec['objective']:.3f}"
    assert page.text("#solver-status") == rec["solver"]["status"]
    # The weight matrix: a row per instance, a column per free robot, the values.
    free = [r["id"] for r in rec["robots"] if r["free"]]
    heads = page.page.locator("#matrix thead th.robot-col").all_inner_texts()
    assert heads == free
    rows = page.page.locator("#matrix tbody tr").all()
    assert [r.get_attribute("data-inst") for r in rows] == [i["id"] for i in rec["instances"]]
    cells = page.page.eval_on_selector_all(
        "#matrix td.w", "tds => tds.map(t => [t.dataset.inst, t.dataset.robot, t.textContent,"
        " t.classList.contains('chosen')])")
    # Format 4 stores only the pairs the assignment considered: the others are blank cells.
    assert {(i, r) for i, r, _, _ in cells} == {(i["id"], r) for i in rec["instances"]
                                                 for r in free}
    got = {(i, r): float(v) for i, r, v, _ in cells if v != ""}
    want = {(i, r): round(w, 1) for i, row in rec["weights"].items() for r, w in row.items()}
    assert got == pytest.approx(want, abs=0.051)
    blanks = len(cells) - len(want)
    note = page.text("#matrix-note")
    assert (f"({blanks} of {len(cells)};" in note) if blanks else ("Blank" not in note)
    chosen = {(i, r) for i, r, _, c in cells if c}
    assert chosen == {(i["id"], i["assigned"]) for i in rec["instances"]
                      if i["assigned"] in free}
    # Instances and the robot each went to; N_min per task; the relaxed levels.
    inst_rows = page.page.eval_on_selector_all(
        "#instances tbody tr", "trs => trs.map(t => [t.dataset.inst, t.cells[6].textContent])")
    assert inst_rows == [[i["id"], i["assigned"] or "-"] for i in rec["instances"]]
    levels = page.page.eval_on_selector_all(
        "#levels tbody tr", "trs => trs.map(t => [t.dataset.task, t.cells[2].textContent, "
        "t.cells[5].textContent])")
    for task, n_min, constraint in levels:
        assert n_min == str(rec["n_min"][task])
        assert (constraint == "relaxed") == (task in rec["relaxed"])
    relaxed = page.text("#relaxed-levels")
    assert (relaxed == "none") == (not rec["relaxed"])


def test_view_is_self_contained(run_dir: Path) -> None:
    html = (run_dir / "view.html").read_text()
    assert "<script src" not in html and "<link" not in html and "@import" not in html
    # The only URL is the SVG namespace (an identifier, never fetched).
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", html))
    assert urls <= {"http://www.w3.org/2000/svg"}, urls
    data = json.loads(re.search(r'<script type="application/json" id="cotransport-data">'
                                r"(.*?)</script>", html, re.S).group(1))
    trace = Trace.load(run_dir)
    lines = [r.to_dict() for r in trace.records]  # the page's records
    assert data["records"] == lines  # as the trace has them
    assert len(trace.records) == CYCLES


def test_view_in_chromium(run_dir: Path, browser: Any, tmp_path: Path) -> None:
    trace = Trace.load(run_dir)
    lines = [r.to_dict() for r in trace.records]  # the page's records
    frames = _frames(trace)
    page = Page(browser, run_dir / "view.html")
    shots = _shots_dir(tmp_path)
    assert page.text("#cycle") == "0"
    assert int(page.page.get_attribute("#slider", "max")) == len(frames) - 1
    # The richest cycle: the most instances, with the displacing robots among them.
    k = max(range(len(trace.records)),
            key=lambda i: (any(r["task"] == "displace" for r in lines[i]["robots"]),
                           len(lines[i]["instances"])))
    rec = lines[k]
    free = [r["id"] for r in rec["robots"] if r["free"]]
    stored = sum(len(row) for row in rec["weights"].values())
    assert stored < len(rec["instances"]) * len(free)  # sparse: some cells are blank
    f = frames.index((k, 0.0))
    page.page.locator("#slider").fill(str(f + 3))  # 1.5 s into the cycle
    assert frames[f + 3] == (k, 1.5)
    assert page.text("#time") == f"{rec['t'] + 1.5:.1f}"
    _check_cycle(page, rec)
    # The robots have moved along their sampled true motion, carried from the estimate.
    motion = rec["truth"]["motion"]
    for j, rob in enumerate(rec["robots"]):
        track = motion["robots"][j]
        cx = float(page.page.get_attribute(f"#robot-{rob['id']} circle", "cx"))
        want = rob["pose"][0] + track[3][0] - track[0][0]
        assert cx == pytest.approx(want, abs=1e-3)
    page.page.screenshot(path=str(shots / "view-cycle.png"))

    # Hovering a robot highlights it, its matrix column and the instances it went to.
    rid = next(r["id"] for r in rec["robots"] if r["free"] and r["act"])
    page.page.hover(f"#robot-{rid}")
    hl_cols = page.page.eval_on_selector_all("#matrix th.robot-col.hl",
                                             "ths => ths.map(t => t.textContent)")
    assert hl_cols == [rid]
    hl_insts = set(page.page.eval_on_selector_all(
        "#instances tbody tr.hl", "trs => trs.map(t => t.dataset.inst)"))
    rob = next(r for r in rec["robots"] if r["id"] == rid)
    assert hl_insts == {rob["sense"], rob["act"]} - {None}
    assert page.page.locator(f"#robot-{rid}.hl").count() == 1
    page.page.screenshot(path=str(shots / "view-hover-robot.png"))
    # Hovering an instance's row highlights the robot it went to and its matrix row.
    inst = next(i for i in rec["instances"] if i["assigned"] and i["task"] == "displace")
    page.page.hover(f"#instances tbody tr[data-inst='{inst['id']}']")
    assert page.page.locator(f"#robot-{inst['assigned']}.hl").count() == 1
    hl_cells = page.page.eval_on_selector_all(
        "#matrix td.w.hl", "tds => tds.map(t => t.dataset.inst)")
    assert hl_cells and set(hl_cells) == {inst["id"]}

    # Keyboard: a cycle forward and back; the panels follow.
    page.page.mouse.move(5, 5)
    page.page.keyboard.press("ArrowRight")
    _check_cycle(page, lines[k + 1])
    assert page.text("#time") == f"{lines[k + 1]['t']:g}"
    page.page.keyboard.press("ArrowLeft")
    page.page.keyboard.press("ArrowLeft")
    _check_cycle(page, lines[k - 1])
    # Play runs the clock on (at 1x, from the start: far from the end); pause stops it.
    page.page.keyboard.press("Home")
    assert page.text("#cycle") == "0"
    page.page.select_option("#speed", "1")
    page.page.click("#play")
    page.page.wait_for_timeout(700)
    page.page.click("#play")
    paused = float(page.text("#time"))
    assert 0 < paused < 3
    page.page.wait_for_timeout(200)
    assert float(page.text("#time")) == paused
    # The last frame: the trace's last cycle.
    page.page.keyboard.press("End")
    _check_cycle(page, lines[-1])
    page.page.screenshot(path=str(shots / "view-end.png"))
    assert page.errors == []
    assert page.requests == []
    page.page.close()


def test_view_of_an_old_trace(tmp_path: Path, browser: Any) -> None:
    """A format-2 trace (no pose samples, no `why`, no `priority`) opens, one frame a
    cycle, with a note saying why motion jumps."""
    run = tmp_path / "old"
    write_trace(run, n_cycles=12, end=False, format_2=True)
    trace = Trace.load(run)
    lines = [r.to_dict() for r in trace.records]  # the page's records
    assert trace.header["format"] == 2 and "objects" in lines[0]
    path = run / "view.html"
    path.write_text(view_html(trace))
    page = Page(browser, path)
    assert int(page.page.get_attribute("#slider", "max")) == len(trace.records) - 1
    assert "no pose samples" in page.text("#warnings")
    page.page.locator("#slider").fill("5")
    assert page.text("#cycle") == str(lines[5]["cycle"])
    assert page.text("#status") == lines[5]["objects"][0]["status"]
    page.page.keyboard.press("End")
    assert "no end line" in page.text("#within")
    page.page.screenshot(path=str(_shots_dir(tmp_path) / "view-old-trace.png"))
    assert page.errors == []
    assert page.requests == []
    page.page.close()


def test_view_of_a_light_trace(tmp_path: Path, browser: Any) -> None:
    """A light trace (format 7) opens; the page says what it leaves out, and the weight
    matrix lists the kept instances with no weights."""
    text = (ROOT / "scenarios" / "sim1.yaml").read_text()
    scenario = tmp_path / "sim1-short.yaml"
    scenario.write_text(re.sub(r"(?m)^duration: .*$", f"duration: {CYCLES * 3}", text))
    run = tmp_path / "light"
    assert cli.main(["run", str(scenario), "--out", str(run), "--no-plots", "--quiet",
                     "--trace-detail", "light"]) == 1
    assert json.loads((run / "summary.json").read_text())["status"] == "timeout"
    trace = Trace.load(run)
    lines = [r.to_dict() for r in trace.records]  # the page's records
    assert trace.detail == "light"
    path = run / "view.html"
    path.write_text(view_html(trace))
    page = Page(browser, path)
    assert "a light trace" in page.text("#warnings")
    legend = page.page.inner_text("body")
    assert "light trace: what it saw and the gray cells not recorded" in legend
    assert "the shot saw nothing" not in legend and "cell that needs searching" not in legend
    assert f"trace format {LIGHT_FORMAT} (light)" in page.text("#subtitle")
    page.page.locator("#slider").fill("5")
    assert page.text("#cycle") == str(lines[5]["cycle"])
    assert "A light trace records no weights" in page.text("#matrix-note")
    # The required instances counted in full, though only the assigned are listed.
    required = lines[5]["instance_counts"]["search"][1]
    assert required > sum(i["task"] == "search" for i in lines[5]["instances"])
    row = page.page.locator('#levels tr[data-task="search"] td').all_inner_texts()
    assert row[3] == str(required)
    rows = page.page.locator("#matrix tbody tr").count()
    assert rows == len(lines[5]["instances"]) > 0
    assert page.page.locator("#matrix td.w").count() == 0 or \
        all(not t.strip() for t in page.page.locator("#matrix td.w").all_inner_texts())
    page.page.screenshot(path=str(_shots_dir(tmp_path) / "view-light-trace.png"))
    assert page.errors == []
    assert page.requests == []
    page.page.close()


def test_view_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["view", str(tmp_path)]) == 2
    assert "holds no trace.jsonl" in capsys.readouterr().err
    (tmp_path / "trace.jsonl").write_text('{"header": {"format": 3, "scenario": {}}}\n')
    assert cli.main(["view", str(tmp_path)]) == 2
    assert "no cycle records" in capsys.readouterr().err
    assert not (tmp_path / "view.html").exists()


SLOTS = {"sense": {"sense"}, "act": {"act"}, "sense+act": {"sense", "act"}}


def _pi_change(rec: dict[str, Any], iid: str, k: str) -> tuple[float, float | str | None]:
    """PI had robot `k` taken instance `iid` from the robot `a` that did, everything else
    kept (the viewer's rule, worked out here from the record): w_ik - w_ia, less the
    weights of k's instances on the abilities `iid` needs; and with the exchange (`a`
    takes those in turn, + their weights on `a`; "n/r" when one is not recorded, None
    when there is nothing to exchange)."""
    weights = rec["weights"]
    by_id = {i["id"]: i for i in rec["instances"]}
    a = by_id[iid]["assigned"]
    need = SLOTS[by_id[iid]["ability"]]
    rob = next(r for r in rec["robots"] if r["id"] == k)
    given_up = {rob[slot] for slot in sorted(need) if rob[slot] and rob[slot] != iid}
    drop = (weights[iid][k] - (weights[iid][a] if a else 0.0)
            - sum(weights[x][k] for x in given_up))
    if not given_up or not a or any(not SLOTS[by_id[x]["ability"]] <= need for x in given_up):
        return drop, None
    back = [weights.get(x, {}).get(a) for x in given_up]
    return drop, ("n/r" if None in back else drop + sum(v for v in back if v is not None))


def test_view_says_why_a_pair(run_dir: Path, browser: Any, tmp_path: Path) -> None:
    """Clicking a weight shows its terms (format 8: they add up to it) and, for every
    robot with a weight for that instance, how PI would change had it taken the instance;
    the chosen pair's marker leaves four-digit weights readable, and 'activity' keeps the
    world panel's size."""
    trace = Trace.load(run_dir)
    lines = [r.to_dict() for r in trace.records]
    # A cycle whose displacing instance several robots could take (sim1: box found).
    k, iid = next((k, i["id"]) for k, rec in enumerate(lines) for i in rec["instances"]
                  if i["task"] == "displace" and i["assigned"]
                  and len(rec["weights"].get(i["id"], {})) > 2)
    rec = lines[k]
    inst = next(i for i in rec["instances"] if i["id"] == iid)
    others = [r for r in rec["weights"][iid] if r != inst["assigned"]]
    rid = max(others, key=lambda r: rec["weights"][iid][r])  # the best-weighted rival
    page = Page(browser, run_dir / "view.html")
    assert "Click a weight" in page.text("#pair")
    page.page.evaluate(f"window.cotransportView.showCycle({k})")
    page.page.click(f"#matrix td.w[data-inst='{iid}'][data-robot='{rid}']")
    assert page.page.locator("#matrix td.w.picked").count() == 1
    head = page.text("#pair-head")
    assert iid in head and rid in head and f"w = {rec['weights'][iid][rid]:.3f}" in head
    assert f"taken by {inst['assigned']}" in head
    # The terms, as recorded, and their sum: the weight.
    terms = rec["terms"][iid][rid]
    assert set(terms) == {"config_task", "config_rob"}
    rows = page.page.eval_on_selector_all(
        "#pair-terms tbody tr", "trs => trs.map(t => [t.dataset.term, t.cells[2].textContent])")
    assert rows == [["config_task", f"{terms['config_task']:.3f}"],
                    ["config_rob", f"{terms['config_rob']:.3f}"],
                    ["sum", f"{rec['weights'][iid][rid]:.3f}"]]
    # config_rob split into C1, d and alpha: d from the recorded pose to the target.
    rob = next(r for r in rec["robots"] if r["id"] == rid)
    d = math.dist(rob["pose"][:2], inst["target"])
    assert f"d = {d:.3f} m" in page.text("#pair-terms")
    # Had another robot taken it: PI's change, robot by robot.
    alt = page.page.eval_on_selector_all(
        "#pair-alt tbody tr",
        "trs => trs.map(t => [t.dataset.robot, t.cells[3].textContent, t.cells[4].textContent])")
    assert [r for r, _, _ in alt] == list(rec["weights"][iid])
    for robot, shown, exchange in alt:
        if robot == inst["assigned"]:
            assert (shown, exchange) == ("0", "-")
            continue
        drop, swap = _pi_change(rec, iid, robot)
        assert float(shown) == pytest.approx(drop, abs=1.5e-3), robot
        if swap is None or swap == "n/r":
            assert exchange == ("-" if swap is None else "n/r"), robot
        else:
            assert float(exchange) == pytest.approx(swap, abs=1.5e-3), robot
    # The optimum: no single change raises PI (the paper's program is exact).
    assert all(float(v) <= 1e-6 for _, v, _ in alt)
    assert all(float(x) <= 1e-6 for _, _, x in alt if x not in ("-", "n/r"))
    pi = sum(rec["weights"][i["id"]][i["assigned"]] for i in rec["instances"]
             if i["assigned"] in rec["weights"].get(i["id"], {}))
    assert pi == pytest.approx(rec["objective"], abs=0.05)
    assert f"{pi:.3f} from the recorded weights" in page.text("#pair-note")
    page.page.locator("#pair-panel").screenshot(path=str(_shots_dir(tmp_path) / "view-pair.png"))
    # The chosen pair's marker (left of the number) covers no digit, four-digit ones too.
    gaps = page.page.eval_on_selector_all(
        "#matrix td.chosen", "tds => tds.map(t => { const r = document.createRange(); "
        "r.selectNodeContents(t); return [t.textContent, r.getBoundingClientRect().left"
        " - t.getBoundingClientRect().left]; })")
    assert any(len(text.split(".")[0]) >= 4 for text, _ in gaps)
    assert all(gap >= 12 for _, gap in gaps), gaps
    # 'activity' zooms in without shrinking the world panel.
    page.page.click("#fit-world")
    before = page.page.locator("#world").bounding_box()
    view = page.page.get_attribute("#world", "viewBox")
    page.page.click("#fit-activity")
    assert page.page.get_attribute("#world", "viewBox") != view
    after = page.page.locator("#world").bounding_box()
    assert after["width"] == pytest.approx(before["width"], abs=1)
    assert after["height"] == pytest.approx(before["height"], abs=1)
    # The known obstacles are labelled with the scenario's names (truth_id).
    named = {ob["truth_id"] for ob in rec["known_obstacles"] if ob.get("truth_id")}
    labels = page.page.eval_on_selector_all("#layer-labels text.obstacle-label",
                                            "ts => ts.map(t => t.textContent)")
    assert named and all(any(label.startswith(n) for label in labels) for n in named)
    assert any(f"[{n}]" in page.text(f"#matrix th.inst[data-inst='{iid}']") for n in named)
    assert page.errors == []
    assert page.requests == []
    page.page.close()


def test_view_draws_a_reclassed_displaced_box_as_a_box(tmp_path: Path, browser: Any) -> None:
    """A box seen moved that the planner reclassed unremovable (its pushes made no
    progress) is drawn in the removable style with a dashed rim, as in the figures; a
    wall stays fixed."""
    from tests.helpers.tracegen import reclassed_box_trace

    header, records, end, _ = reclassed_box_trace()
    trace = Trace.from_records(header, records, end)
    last = trace.records[-1]
    assert any(o.id == "ob1" and not o.removable for o in last.known_obstacles)
    walls = [o.id for o in last.known_obstacles if not o.removable and o.id != "ob1"]
    path = tmp_path / "view.html"
    path.write_text(view_html(trace))
    page = Page(browser, path)
    page.page.keyboard.press("End")
    assert page.text("#cycle") == str(last.cycle)
    box = page.page.locator('#world g[data-obstacle="ob1"]')
    assert box.get_attribute("data-style") == "removable"
    assert box.locator("polygon").first.get_attribute("stroke-dasharray") == "4 2"
    assert "reclassed unremovable" in (box.locator("title").text_content() or "")
    for wid in walls:
        assert page.page.locator(f'#world g[data-obstacle="{wid}"]').get_attribute(
            "data-style") == "fixed"
    assert page.errors == []
    page.page.close()
