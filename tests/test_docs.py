"""The docs do not drift from the code (README.md and docs/; fast, uses no ROS).

- every `./bob VERB` they name is a verb of tools/bob_cli.py (and `./bob bench X` a bench);
- every repository path they name (`src/...`, `tools/...`, `docs/...` in code or links),
  every package path (`bob_sim/envs/...`), message (`bob_interfaces/msg/X`) and Python
  name (`bob_policy.nodes.policy_node.EarlyInputs`) exists, and every link's #anchor is a heading;
- every shipped policy in src/bob_policy/policies/ has its row in docs/policies.md;
- every experiment note is linked from a topic page; the README stays short.
"""
from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
POLICIES = ROOT / "src" / "bob_policy" / "policies"
# Pages another engineer is writing, linked already. Remove an entry once its page is in.
PENDING: set[str] = set()
ROOTS = ("src/", "tools/", "docs/", "tests/", "vendor/", ".ci/")
TOP_FILES = {"Makefile", "README.md", "colcon.meta", "pytest.ini"}
README_MAX_LINES = 250

FENCE = re.compile(r"^```.*?^```", re.S | re.M)
INLINE = re.compile(r"`([^`]+)`")
LINK = re.compile(r"\]\(([^)\s]+)\)")
VERB = re.compile(r"\./bob\s+([a-z][a-z-]*)(?:[ \t]+([a-z][a-z\\|]*))?")
PLACEHOLDER = re.compile(r"[A-Z][A-Z0-9_]*[A-Z0-9]|(?<![A-Za-z])[A-Z](?![a-z])")


def _cli():
    spec = importlib.util.spec_from_file_location("bob_cli", ROOT / "tools" / "bob_cli.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


def _texts():
    return [(doc, doc.read_text()) for doc in DOCS]


def _code_tokens(text: str) -> list[str]:
    """Words inside fenced code blocks and inline code spans."""
    spans = [m.group(0) for m in FENCE.finditer(text)]
    spans += INLINE.findall(FENCE.sub("", text))
    return [t for span in spans for t in span.split()]


def _clean(token: str) -> str:
    return token.lstrip("\"'([{<").rstrip("\"',;:)]}>.")


def _exists(rel: str) -> bool:
    if rel in PENDING or (ROOT / rel).exists():
        return True
    pattern = PLACEHOLDER.sub("*", rel).rstrip("/")   # NAME, APP, CLIP ...: any
    return "*" in pattern and any(ROOT.glob(pattern))


def _package_path(token: str) -> str | None:
    """`bob_sim/envs/strike.py` -> src/bob_sim/bob_sim/envs/strike.py; messages by their type."""
    m = re.match(r"(bob_[a-z_]+)/", token)
    if not m or not (ROOT / "src" / m.group(1)).is_dir():
        return None
    msg = re.fullmatch(r"bob_interfaces/(msg|srv)/(\w+)", token)
    if msg:
        return f"src/bob_interfaces/{msg.group(1)}/{msg.group(2)}.{msg.group(1)}"
    return f"src/{m.group(1)}/{token}"


def _python_name_ok(ref: str) -> bool:
    """bob_pkg.module[.Name]: the module exists and defines Name."""
    parts = ref.split(".")
    path = ROOT / "src" / parts[0] / parts[0]
    if not path.is_dir():
        return False
    i = 1
    while i < len(parts) and (path / parts[i]).is_dir():
        path, i = path / parts[i], i + 1
    if i < len(parts) and (path / f"{parts[i]}.py").is_file():
        path, i = path / f"{parts[i]}.py", i + 1
    elif path.is_dir():
        path = path / "__init__.py"
    if i == len(parts):
        return path.exists()
    name = re.escape(parts[i])
    return bool(re.search(rf"^\s*(def|class)\s+{name}\b|^{name}\s*[:=]", path.read_text(), re.M))


def _slugs(markdown: str) -> set[str]:
    """GitHub's heading anchors."""
    seen: dict[str, int] = {}
    out = set()
    for heading in re.findall(r"^#{1,6}\s+(.+?)\s*$", FENCE.sub("", markdown), re.M):
        slug = re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def test_every_bob_verb_named_exists():
    cli = _cli()
    verbs, benches = set(cli.VERBS), set(cli.BENCHES)
    wrong, named = [], 0
    for doc, text in _texts():
        for m in VERB.finditer(text):
            named += 1
            verb, arg = m.group(1), m.group(2)
            if verb not in verbs:
                wrong.append(f"{_rel(doc)}: ./bob {verb} (verbs: {sorted(verbs)})")
            elif verb == "bench" and arg:
                wrong += [f"{_rel(doc)}: ./bob bench {b} (benches: {sorted(benches)})"
                          for b in re.split(r"\\?\|", arg) if b and b not in benches]
    assert named > 20, "the docs name hardly any ./bob verb: is the pattern still right?"
    assert not wrong, "docs name ./bob verbs that tools/bob_cli.py does not have:\n" + "\n".join(wrong)


def test_every_repository_path_named_exists():
    missing, checked = [], 0
    for doc, text in _texts():
        for token in map(_clean, _code_tokens(text)):
            if "://" in token:
                continue
            if token.startswith(ROOTS) or token in TOP_FILES:
                rel = token
            else:
                rel = _package_path(token)
                if rel is None:
                    if (re.fullmatch(r"bob_[a-z_]+(\.[A-Za-z_]\w*)+", token)
                            and (ROOT / "src" / token.split(".")[0]).is_dir()):
                        checked += 1
                        if not _python_name_ok(token):
                            missing.append(f"{_rel(doc)}: Python name `{token}`")
                    continue
            checked += 1
            if not _exists(rel):
                missing.append(f"{_rel(doc)}: `{token}` ({rel})")
    assert checked > 50, "the docs name hardly any path: is the pattern still right?"
    assert not missing, "docs name paths or names the repository does not have:\n" + "\n".join(missing)


def test_every_link_resolves():
    broken = []
    for doc, text in _texts():
        for target in LINK.findall(FENCE.sub("", text)):
            if re.match(r"[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            dest = (doc.parent / path).resolve() if path else doc
            try:
                rel = _rel(dest)
            except ValueError:
                broken.append(f"{_rel(doc)}: {target} (outside the repository)")
                continue
            if rel in PENDING:
                continue
            if not dest.exists():
                broken.append(f"{_rel(doc)}: {target} (no {rel})")
            elif anchor and dest.suffix == ".md" and anchor not in _slugs(dest.read_text()):
                broken.append(f"{_rel(doc)}: {target} (no heading #{anchor} in {rel})")
    assert not broken, "broken links:\n" + "\n".join(broken)


def test_every_shipped_policy_has_its_row_in_the_results_page():
    page = (ROOT / "docs" / "policies.md").read_text()
    shipped = sorted(p.parent.name for p in POLICIES.glob("*/policy.json"))
    assert shipped, f"no shipped policies found in {POLICIES}"
    missing = [name for name in shipped if not re.search(rf"^\|\s*`{re.escape(name)}`\s*\|", page, re.M)]
    assert not missing, f"docs/policies.md has no results row for {missing} (a table row starting | `NAME` |)"


def test_every_experiment_note_is_linked_from_a_topic_page():
    notes = sorted(p for p in (ROOT / "docs" / "experiments").glob("*.md") if p.name != "README.md")
    assert notes
    for note in notes:
        assert re.fullmatch(r"\d{4}-\d{2}-\d{2}-[a-z0-9-]+\.md", note.name), f"{note.name}: not YYYY-MM-DD-topic.md"
    pages = [(ROOT / "docs").glob("*.md"), [ROOT / "README.md"]]
    linked = {(doc.parent / t.partition("#")[0]).resolve()
              for group in pages for doc in group for t in LINK.findall(doc.read_text())}
    orphans = [_rel(n) for n in notes if n.resolve() not in linked]
    assert not orphans, f"experiment notes no topic page links to: {orphans}"


def test_the_readme_stays_short():
    lines = (ROOT / "README.md").read_text().count("\n")
    assert lines <= README_MAX_LINES, f"README.md has {lines} lines (at most {README_MAX_LINES}): move detail to docs/"


@pytest.mark.parametrize("text, broken", [
    ("`./bob demo` and `./bob bench sim`", False),
    ("`./bob fly`", True),
    ("`./bob bench warp`", True),
])
def test_the_verb_check_tells_a_real_verb_from_a_made_up_one(text, broken):
    cli = _cli()
    bad = [m for m in VERB.finditer(text) if m.group(1) not in cli.VERBS
           or (m.group(1) == "bench" and m.group(2) and m.group(2) not in cli.BENCHES)]
    assert bool(bad) == broken


def test_the_path_check_tells_a_real_path_from_a_made_up_one():
    assert _exists("src/bob_policy/policies/NAME/policy.json")
    assert _exists("src/bob_sim/launch/app_APP.launch.py")
    assert not _exists("src/bob_policy/policies/NAME/weights.pt")
    assert _package_path("bob_interfaces/msg/TaskGoal") == "src/bob_interfaces/msg/TaskGoal.msg"
    assert _python_name_ok("bob_policy.nodes.policy_node.EarlyInputs")
    assert not _python_name_ok("bob_policy.nodes.policy_node.LateInputs")
