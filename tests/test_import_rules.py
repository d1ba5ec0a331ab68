"""Who may import whom (CONTRIBUTING.md): a forbidden arrow in the package fails this test.

Every import statement of every module is read from the source (including imports inside functions),
so a lazy import cannot hide an arrow. The checker is tested on a small package written here, with a
forbidden import added on purpose, so that a checker that finds nothing cannot pass.
"""

from __future__ import annotations

import ast
from pathlib import Path

import discforce

PACKAGE = Path(discforce.__file__).parent

# (importer prefix, imported prefix, why). A prefix matches the module and its sub-modules.
FORBIDDEN = [
    ("discforce.analytical", "discforce.dem", "the two models are independent (architecture: boundaries)"),
    ("discforce.dem", "discforce.analytical", "the two models are independent"),
    ("discforce.dem", "discforce.calibrate", "calibration uses the DEM, never the reverse"),
    ("discforce.dem", "discforce.validate", "validation reads DEM results, never the reverse"),
    ("discforce.config", "discforce.dem", "configuration does not import scenarios or post-processing"),
    ("discforce.config", "discforce.analytical", "configuration does not import a model"),
    ("discforce.config", "discforce.validate", "configuration does not import validation"),
    ("discforce.analytical", "discforce.validate", "a model does not import its validation"),
    ("discforce.io", "discforce.dem", "file formats know no scenario"),
]
LIBRARY = ("discforce.analytical", "discforce.dem", "discforce.calibrate", "discforce.validate", "discforce.config",
           "discforce.io", "discforce.data", "discforce.errors", "discforce.study")
# calibrate and validate may use the DEM through its public API only (discforce.dem, not its modules)
PUBLIC_ONLY = {"discforce.calibrate": "discforce.dem", "discforce.validate": "discforce.dem"}
PUBLIC_EXCEPTIONS = {"discforce.dem.summary"}  # the typed results: part of the public API's module set


def _module_name(path: Path, root: Path, package: str) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = [package, *rel.parts]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports_of(path: Path, module: str) -> list[tuple[str, int]]:
    """(imported module, line) for every import in a file, relative imports resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    pkg = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            out.append((base, node.lineno))
            out += [(f"{base}.{a.name}", node.lineno) for a in node.names]  # "from x import submodule"
    return out


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def violations(root: Path, package: str = "discforce") -> list[str]:
    """Every forbidden arrow in the package at ``root``, as 'file:line: importer -> imported (why)'."""
    found = []
    for path in sorted(root.rglob("*.py")):
        me = _module_name(path, root, package)
        for name, line in imports_of(path, me):
            where = f"{path.relative_to(root)}:{line}: {me} -> {name}"
            is_cli = _under(me, f"{package}.cli")
            if not is_cli and (_under(name, f"{package}.cli") or _under(name, "typer")):
                if any(_under(me, lib.replace("discforce", package)) for lib in LIBRARY):
                    found.append(f"{where} (only {package}.cli imports the command line and typer)")
            for a, b, why in FORBIDDEN:
                a, b = a.replace("discforce", package), b.replace("discforce", package)
                if _under(me, a) and _under(name, b):
                    found.append(f"{where} ({why})")
            for user, api in PUBLIC_ONLY.items():
                user, api = user.replace("discforce", package), api.replace("discforce", package)
                exempt = {e.replace("discforce", package) for e in PUBLIC_EXCEPTIONS}
                if _under(me, user) and _under(name, api) and name != api and not any(_under(name, e) for e in exempt):
                    # "from discforce.dem import X" records discforce.dem.X: allowed when X is not a module
                    parent, _, leaf = name.rpartition(".")
                    if parent == api and not (root / Path(*name.split(".")[1:])).exists() \
                            and not (root / Path(*name.split(".")[1:])).with_suffix(".py").exists():
                        continue
                    found.append(f"{where} ({user} uses {api}'s public API only)")
    return found


def test_the_package_has_no_forbidden_import():
    assert violations(PACKAGE) == []


def _toy_package(tmp_path: Path) -> Path:
    root = tmp_path / "toy"
    for sub in ("analytical", "dem", "dem/scenarios", "cli", "config", "calibrate"):
        (root / sub).mkdir(parents=True, exist_ok=True)
        (root / sub / "__init__.py").write_text("")
    (root / "__init__.py").write_text("")
    (root / "dem" / "__init__.py").write_text("from toy.dem.scenarios import start\n")
    (root / "dem" / "scenarios" / "__init__.py").write_text("def start():\n    pass\n")
    (root / "cli" / "__init__.py").write_text("import typer\nfrom toy.dem import start\n")
    (root / "calibrate" / "search.py").write_text("from toy.dem import start\n")
    (root / "analytical" / "model.py").write_text("import math\n")
    return root


def test_the_checker_passes_a_clean_package(tmp_path):
    assert violations(_toy_package(tmp_path), "toy") == []


def test_the_checker_finds_each_kind_of_forbidden_import(tmp_path):
    root = _toy_package(tmp_path)
    (root / "analytical" / "model.py").write_text("def f():\n    from toy.cli import app\n    import toy.dem\n")
    (root / "config" / "__init__.py").write_text("from toy.dem.scenarios import start\n")
    (root / "calibrate" / "search.py").write_text("from toy.dem.scenarios import start\n")
    (root / "dem" / "scenarios" / "__init__.py").write_text("from ...calibrate import search\n")
    found = "\n".join(violations(root, "toy"))
    assert "toy.analytical.model -> toy.cli" in found and "only toy.cli imports" in found
    assert "toy.analytical.model -> toy.dem" in found
    assert "toy.config -> toy.dem.scenarios" in found
    assert "toy.calibrate.search -> toy.dem.scenarios" in found and "public API only" in found
    assert "toy.dem.scenarios -> toy.calibrate" in found  # a relative import resolved
