"""mkdocs hooks: the site's front page is the README (one text, not two copies).

The README's links point into docs/ from the repository's root; on the site
they are relative to docs/ itself.
"""

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def on_page_read_source(page, config):
    if page.file.src_uri == "index.md":
        return README.read_text().replace("](docs/", "](")
    return None


def on_page_markdown(markdown, page, config, files):
    if "{{ quantities_table }}" in markdown:
        from nucdeform.model.quantities import QUANTITIES

        rows = ["| name | unit | meaning |", "| --- | --- | --- |"]
        rows += [f"| `{q.name}` | {q.unit or '-'} | {q.description} |" for q in QUANTITIES.values()]
        markdown = markdown.replace("{{ quantities_table }}", "\n".join(rows))
    if "{{ ranges_table }}" in markdown:
        from nucdeform.model.parameters import LIMITS, SECTION_RANGES, Parameters

        rows = ["| parameter | allowed | why |", "| --- | --- | --- |"]
        for name in Parameters.names():
            if name in LIMITS:
                rows.append(f"| `{name}` | {LIMITS[name].text} | {LIMITS[name].reason} |")
            else:
                allowed, _, why = SECTION_RANGES[name].partition(": ")
                rows.append(f"| `{name}` | {allowed} | {why} |")
        markdown = markdown.replace("{{ ranges_table }}", "\n".join(rows))
    if "{{ contact_formulations_table }}" in markdown:
        markdown = markdown.replace("{{ contact_formulations_table }}", contact_formulations_table())
    if "{{ numerics_table }}" in markdown:
        markdown = markdown.replace("{{ numerics_table }}", numerics_table())
    return markdown


# the modules whose fixed numerical constants (tolerances, factors) the docs list with the
# reason their comment gives
NUMERICS = ("mechanics/solver.py", "mechanics/linear.py", "mechanics/contact.py", "orchestration/path.py",
            "model/engulfment.py")  # fmt: skip


def numerics_table() -> str:
    """Every upper-case numerical constant of NUMERICS with its value and the comment above
    it (a group of constants under one comment shares it): generated, so that it cannot
    drift from the code."""
    import ast

    source = Path(__file__).resolve().parent.parent / "src" / "nucdeform"
    rows = ["| constant | value | why |", "| --- | --- | --- |"]
    for module in NUMERICS:
        text = (source / module).read_text()
        lines = text.splitlines()
        reason = ""
        for node in ast.parse(text).body:
            if not (isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)):
                continue
            name = node.targets[0].id
            if not name.isupper() or not isinstance(node.value, (ast.Constant, ast.Tuple)):
                continue
            comment, k = [], node.lineno - 2
            while k >= 0 and lines[k].lstrip().startswith("#"):
                comment.insert(0, lines[k].lstrip("# ").strip())
                k -= 1
            reason = " ".join(comment) or reason  # a constant right under another shares its comment
            value = ast.get_source_segment(text, node.value)
            if isinstance(node.value, ast.Constant) and not isinstance(node.value.value, (int, float)):
                continue  # names (HOLD, ORDERING's string) are not numerics
            why = reason.replace("|", "\\|")  # a modulus |x| inside a table cell
            rows.append(f"| `{module.removesuffix('.py').replace('/', '.')}.{name}` | `{value}` | {why} |")
    return "\n".join(rows)


SPHINX_ROLE = re.compile(r":(?:func|class|mod|meth|data|attr|exc):\s*(<code>)")


def on_page_content(html, page, config, files):
    # the docstrings cross-reference in Sphinx's roles (:func:`name`), which the API
    # reference renders as code: the role's name is dropped
    return SPHINX_ROLE.sub(r"\1", html)


MEASUREMENTS = Path(__file__).resolve().parent / "measurements"


def _measured(name: str) -> tuple[str, list[dict]]:
    """A benchmark's JSON lines as committed under docs/measurements (its first line says
    which commit and machine measured them)."""
    import json

    lines = (MEASUREMENTS / f"{name}.jsonl").read_text().splitlines()
    head, rows = json.loads(lines[0]), [json.loads(line) for line in lines[1:] if line.strip()]
    return f"measured at commit {head['commit']} on {head['machine']}", rows


def contact_formulations_table() -> str:
    """benchmarks/contact_formulations.py's output as a table, one column per formulation."""
    where, rows = _measured("contact_formulations")
    solves = {r["formulation"]: r for r in rows if r["benchmark"] == "contact_formulations"}
    paths = {r["formulation"]: r for r in rows if r["benchmark"] == "contact_formulations_path"}
    names = list(solves)
    shown = [
        ("paper's case: Newton iterations", lambda r: f"{r['newton_iterations']}"),
        ("augmentations", lambda r: f"{r['augmentations']}"),
        ("solve (s, median)", lambda r: f"{r['solve_s']:.2f}"),
        ("c/a", lambda r: f"{r['aspect_ratio']:.4f}"),
        ("wall at contact (nm)", lambda r: f"{r['actin_thickness_at_contact_nm']:.1f}"),
        ("indirect force (nN)", lambda r: f"{r['indirect_force_nN']:.3f}"),
        ("max contact pressure (kPa)", lambda r: f"{r['max_contact_pressure_kPa']:.3f}"),
        ("max overlap (nm)", lambda r: f"{r['max_penetration_nm']:.2f}"),
        ("mesh error of c/a", lambda r: f"{100 * r['mesh_error_aspect_ratio']:.2f} %"),
        ("mesh error of the wall", lambda r: f"{100 * r['mesh_error_actin_thickness_at_contact_nm']:.2f} %"),
        ("mesh error of the peak pressure", lambda r: f"{100 * r['mesh_error_max_contact_pressure_kPa']:.2f} %"),
        ("mesh error of the indirect force", lambda r: f"{100 * r['mesh_error_indirect_force_nN']:.2f} %"),
    ]
    table = ["| | " + " | ".join(f"`{n}`" for n in names) + " |", "|---" * (len(names) + 1) + "|"]
    table += [f"| {label} | " + " | ".join(show(solves[n]) for n in names) + " |" for label, show in shown]
    if paths:
        path_rows = [
            ("path: Newton iterations", lambda r: f"{r['newton_iterations']}"),
            ("path: wall time (s)", lambda r: f"{r['wall_s']:.0f}"),
            ("path: f_max (nN)", lambda r: f"{r['f_max_nN']:.3f}"),
            ("path: force ripple, max (nN)", lambda r: f"{r['ripple_max_nN']:.3f}"),
            ("path: force ripple, median (nN)", lambda r: f"{r['ripple_median_nN']:.3f}"),
        ]
        table += [f"| {label} | " + " | ".join(show(paths[n]) for n in names) + " |" for label, show in path_rows]
    return "\n".join(table) + f"\n\n({where}.)"
