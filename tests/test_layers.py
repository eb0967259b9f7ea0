"""The package's layers: imports flow one way, and the library defers no import but
of optional dependencies (the CLI, on top, may defer each command's imports)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "src" / "nucdeform"

# lower number = lower layer; a module may import from its own layer or below
LAYERS = {"validation": 0, "mechanics": 1, "model": 2, "imaging": 2, "kinetics": 2, "verification": 3, "io": 3,
          "orchestration": 4, "api": 5, "cli": 6, "__init__": 6}  # fmt: skip
# optional dependencies, and the imaging layer (it needs the imaging extra), imported where used
OPTIONAL = {"pandas", "distributed", "mpl_toolkits", "trackpy", "skimage", "tifffile", "imaging", "jax", "numpyro",
            "dask", "arviz"}  # fmt: skip


def _layer(module: str) -> str:
    return module.split(".")[0]


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path, ".".join(path.relative_to(PACKAGE).with_suffix("").parts)


def _imports(path: Path, dotted: str):
    """(target module inside nucdeform or None, the node, whether at module level)."""
    tree = ast.parse(path.read_text())
    package = dotted.split(".")[:-1] if path.name != "__init__.py" else dotted.split(".")[:-1]
    top_level = {id(node) for node in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
                names = [target] if node.module else [".".join(base + [a.name]) for a in node.names]
                for name in names:
                    yield name or "__init__", node, id(node) in top_level
            else:
                yield ("external:" + node.module), node, id(node) in top_level
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield ("external:" + alias.name), node, id(node) in top_level


@pytest.mark.parametrize("path, dotted", list(_modules()), ids=lambda v: v if isinstance(v, str) else "")
def test_no_module_imports_from_a_higher_layer(path, dotted):
    own = LAYERS[_layer(dotted)]
    for target, node, _ in _imports(path, dotted):
        if target.startswith("external:") or target == "__init__":
            continue
        layer = _layer(target)
        if layer not in LAYERS or layer == "__init__":  # the package itself, e.g. `from .. import __version__`
            continue
        line = node.lineno
        assert LAYERS[layer] <= own, f"{dotted} (layer {own}) imports {target} (layer {LAYERS[layer]}), line {line}"


# the top layer (the command line and the Python API) loads each driver where it is first
# called, so that a command does not import what another needs (scipy.stats, the population fit)
@pytest.mark.parametrize(
    "path, dotted",
    [m for m in _modules() if _layer(m[1]) not in ("cli", "api")],
    ids=lambda v: v if isinstance(v, str) else "",
)
def test_the_library_imports_at_module_level_except_optional_dependencies(path, dotted):
    for target, node, at_top in _imports(path, dotted):
        if at_top:
            continue
        name = target.removeprefix("external:").split(".")[0]
        if dotted == "__init__" or name in OPTIONAL:
            continue
        raise AssertionError(f"{dotted} defers `{ast.unparse(node)}` (line {node.lineno})")


def test_the_layer_map_knows_every_module():
    assert {_layer(dotted) for _, dotted in _modules()} <= set(LAYERS)
