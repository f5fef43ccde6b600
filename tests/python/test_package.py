# SPDX-License-Identifier: MIT
# The package: rodem.__version__ is the CMake project's version; every public name has a
# docstring of its own (more than pybind11's signature line); the type stubs (rodem/__init__.pyi,
# with py.typed beside it) list every public name with the module's parameter names.
import ast
import pathlib
import re

import pytest
import rodem

STUB = pathlib.Path(rodem.__file__).with_name("__init__.pyi")


def public_names():
    names = {n for n in dir(rodem) if not n.startswith("_")} - {"annotations"}
    return names


def members(cls):
    """Public members of a class (its own, not object's), and __init__ where it has its own."""
    own = {n for n in vars(cls) if not n.startswith("_")}
    return own | ({"__init__"} if "__init__" in vars(cls) else set())


def own_doc(obj, name):
    """The docstring less pybind11's signature lines (`name(...) -> T`)."""
    lines = (getattr(obj, "__doc__", None) or "").splitlines()
    return "\n".join(l for l in lines if not l.strip().startswith(name + "(")).strip()


def signature_params(obj, name):
    """Parameter names of pybind11's signature line (self, *args and **kwargs left out)."""
    line = next(l for l in (obj.__doc__ or "").splitlines() if l.startswith(name + "("))
    inner = line[len(name) + 1:line.rindex(")")]
    parts, cur, depth = [], "", 0
    for ch in inner:
        depth += 1 if ch in "([{" else -1 if ch in ")]}" else 0
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    names = [p.split(":")[0].split("=")[0].strip() for p in parts]
    return [n for n in names if n and n not in ("self", "*") and not n.startswith("*")]


def stub_tree():
    mod = ast.parse(STUB.read_text())
    top, classes = {}, {}
    for node in mod.body:
        if isinstance(node, ast.ClassDef):
            classes[node.name] = {}
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    classes[node.name][item.name] = item
                elif isinstance(item, ast.AnnAssign):
                    classes[node.name][item.target.id] = item
            top[node.name] = node
        elif isinstance(node, ast.FunctionDef):
            top[node.name] = node
        elif isinstance(node, ast.AnnAssign):
            top[node.target.id] = node
    return top, classes


def stub_params(fn):
    a = fn.args
    return [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs if x.arg != "self"]


def test_version_is_the_cmake_project_version(root):
    m = re.search(r"project\(rodem VERSION ([0-9.]+)", (root / "CMakeLists.txt").read_text())
    assert rodem.__version__ == m.group(1)


def test_all_lists_every_public_name():
    assert set(rodem.__all__) == public_names() | {"__version__"}


def test_every_public_name_has_a_docstring():
    missing = []
    for name in sorted(public_names()):
        obj = getattr(rodem, name)
        if not own_doc(obj, name):
            missing.append(name)
        if isinstance(obj, type) and not issubclass(obj, BaseException):
            for m in sorted(members(obj)):
                if not own_doc(getattr(obj, m), m):
                    missing.append(f"{name}.{m}")
    assert not missing, f"no docstring: {missing}"


def test_stub_lists_every_public_name_with_its_parameters():
    assert STUB.is_file() and STUB.with_name("py.typed").is_file()
    top, classes = stub_tree()
    assert set(top) - {"_Path", "_Overrides"} == public_names() | {"__version__"}
    for name in public_names():
        obj = getattr(rodem, name)
        if isinstance(obj, type):
            if issubclass(obj, BaseException):
                continue  # (their bases: below)
            assert set(classes[name]) == members(obj), name
            for m, node in classes[name].items():
                if isinstance(node, ast.FunctionDef) and not any(
                        isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list):
                    assert stub_params(node) == signature_params(getattr(obj, m), m), f"{name}.{m}"
        else:
            assert stub_params(top[name]) == signature_params(obj, name), name


@pytest.mark.parametrize("name,base", [("SceneError", ValueError), ("SimulationError", RuntimeError)])
def test_stub_exceptions_have_the_module_bases(name, base):
    node = next(n for n in ast.parse(STUB.read_text()).body if isinstance(n, ast.ClassDef) and n.name == name)
    assert [b.id for b in node.bases] == [base.__name__] and issubclass(getattr(rodem, name), base)
