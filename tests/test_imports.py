"""The package's modules import each other without a circle (imports inside functions and
under `if TYPE_CHECKING:` included), config.py, the bottom layer, imports nothing of the
package, and no module outgrows a newcomer's reading (450 lines; a2c.py 250)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "rl_mapping"


LAYERS = ("", "env", "policies", "learners", "run", "experiments")


def module_name(path: Path) -> str:
    """rl_mapping/env/belief.py → "env.belief"; rl_mapping/config.py → "config"."""
    return ".".join(path.relative_to(PACKAGE).with_suffix("").parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py"}


def imports_of(path: Path) -> set[str]:
    """The package's modules that `path` imports, as `module_name`s (a package's own
    __init__ counts as the package, e.g. "env")."""
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.ImportFrom)
            and node.module
            and node.module.startswith("rl_mapping")
        ):
            base = node.module.removeprefix("rl_mapping").removeprefix(".")
            for alias in node.names:  # `from rl_mapping.env import belief` imports a module
                name = f"{base}.{alias.name}" if base else alias.name
                found.add(name if name in MODULES else base)
        elif isinstance(node, ast.Import):
            found |= {
                a.name.removeprefix("rl_mapping.")
                for a in node.names
                if a.name.startswith("rl_mapping.")
            }
    return found - {module_name(path), ""}


def layer(module: str) -> int:
    return LAYERS.index(module.split(".")[0] if "." in module or module in LAYERS else "")


def test_every_module_lives_in_a_layer_folder_or_the_base():
    assert {m.split(".")[0] for m in MODULES if "." in m} == set(LAYERS[1:])
    assert not [m for m in MODULES if m.count(".") > 1]


def test_no_import_circle_among_the_package_modules():
    graph = {name: imports_of(path) for name, path in MODULES.items()}
    done: set[str] = set()

    def visit(module: str, path: list[str]) -> None:
        if module in path:
            raise AssertionError(
                "import circle: " + " → ".join([*path[path.index(module) :], module])
            )
        if module in done:
            return
        for dep in sorted(graph.get(module, ())):
            visit(dep, [*path, module])
        done.add(module)

    for module in sorted(graph):
        visit(module, [])


def test_no_module_imports_a_folder_above_its_own():
    upward = [
        f"{name} → {dep}"
        for name, path in MODULES.items()
        for dep in imports_of(path)
        if layer(dep) > layer(name)
    ]
    assert not upward, upward


def test_config_imports_only_the_names_and_they_nothing():
    assert imports_of(PACKAGE / "names.py") == set()
    assert imports_of(PACKAGE / "config.py") == {"names"}


def test_no_module_is_longer_than_450_lines_and_a2c_not_over_250():
    lengths = {name: len(path.read_text().splitlines()) for name, path in MODULES.items()}
    assert lengths["learners.a2c"] <= 250
    assert not {name: n for name, n in lengths.items() if n > 450}


def test_the_readme_is_a_front_door_of_at_most_200_lines():
    lines = (PACKAGE.parent / "README.md").read_text().splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines: move findings to docs/"


def test_no_function_in_the_package_is_longer_than_80_lines_without_a_reason():
    """A function over 80 lines must say why in its docstring ("Long because ...")."""
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1  # type: ignore[operator]
                reason = "Long because" in (ast.get_docstring(node) or "")
                if lines > 80 and not reason:
                    long.append(f"{path.name}:{node.name} ({lines} lines)")
    assert not long, long


def test_the_architecture_picture_names_every_module():
    """README's architecture picture (the one place the layers are drawn file by file) names
    every module of the package, so it cannot drift."""
    readme = (PACKAGE.parent / "README.md").read_text()
    picture = readme[readme.index("## Architecture") : readme.index("## Extending it")]
    missing = sorted(
        p.name for p in MODULES.values() if p.name not in picture and p.stem not in picture
    )
    assert not missing, f"add {missing} to README's architecture picture"


PROFILES = ("reproduce", "learned", "beyond", "ablations", "multiagent")


def test_the_profiles_are_siblings_and_the_tables_import_chain_is_short():
    """No profile module imports another (the table command, experiments/__main__.py, imports
    them all), and no import chain inside experiments/ is longer than 3 edges."""
    inside = {
        name: {d for d in imports_of(path) if d.startswith("experiments.")}
        for name, path in MODULES.items()
        if name.startswith("experiments.")
    }
    crossing = [
        f"{name} → {dep}"
        for name, deps in inside.items()
        if name.split(".")[1] in PROFILES
        for dep in deps
        if dep.split(".")[1] in PROFILES
    ]
    assert not crossing, crossing

    def depth(module: str) -> int:
        return max((1 + depth(d) for d in inside.get(module, ())), default=0)

    assert max(map(depth, inside)) <= 3
