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
    return markdown


SPHINX_ROLE = re.compile(r":(?:func|class|mod|meth|data|attr|exc):\s*(<code>)")


def on_page_content(html, page, config, files):
    # the docstrings cross-reference in Sphinx's roles (:func:`name`), which the API
    # reference renders as code: the role's name is dropped
    return SPHINX_ROLE.sub(r"\1", html)
