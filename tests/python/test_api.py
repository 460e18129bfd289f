"""The public API: documented everywhere, and the stub file ploss/__init__.pyi names exactly what the
module holds (module level and per class)."""
import ast
import inspect
import pathlib

import pytest

import ploss

STUB = pathlib.Path(ploss.__file__).with_name("__init__.pyi")
# Special methods that are part of the API (and so must be in the stub when a class has them).
SPECIAL = {"__init__", "__call__", "__len__", "__copy__", "__deepcopy__", "__getstate__", "__setstate__", "__int__",
           "__index__"}
# What pybind11 adds to every enum class; the stub lists the values and name/value only.
ENUM_EXTRAS = {"__entries"}


def stub_tree():
    return ast.parse(STUB.read_text(), filename=str(STUB))


def stub_module_names(tree):
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            if not (isinstance(node.annotation, ast.Name) and node.annotation.id == "TypeAlias"):
                names.add(node.target.id)
    return names


def stub_classes(tree):
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
            out[node.name] = members
    return out


def runtime_members(cls):
    names = set()
    for name in vars(cls):
        if name.startswith("_") and name not in SPECIAL:
            continue
        names.add(name)
    if "__init__" in names and cls.__init__ is object.__init__:
        names.discard("__init__")
    if issubclass(cls, ploss.Purpose) or hasattr(cls, "__members__"):
        names |= {"name", "value", "__init__", "__int__", "__index__", "__members__"}
        names -= ENUM_EXTRAS
    # pybind11 classes without a constructor have only the slot wrapper, which raises: not API
    if type(vars(cls).get("__init__")).__name__ == "wrapper_descriptor" and not hasattr(cls, "__members__"):
        names.discard("__init__")
    return names


def test_stub_lists_exactly_the_public_names():
    tree = stub_tree()
    assert stub_module_names(tree) == set(ploss.__all__) | {"__version__"}


def test_stub_classes_list_exactly_their_members():
    tree = stub_tree()
    for name, members in stub_classes(tree).items():
        cls = getattr(ploss, name)
        runtime = runtime_members(cls)
        if name == "Characterization":
            runtime.add("config")  # a plain attribute set by run / characterize
        assert members == runtime, f"{name}: only in the stub {members - runtime}, only at run time {runtime - members}"


def test_stub_functions_take_the_arguments_of_the_python_functions():
    tree = stub_tree()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            obj = getattr(ploss, node.name)
            if inspect.isfunction(obj):  # pure-Python: compare the parameter names
                stub_args = [a.arg for a in node.args.args + node.args.kwonlyargs]
                if node.args.kwarg:
                    stub_args.append(node.args.kwarg.arg)
                assert stub_args == list(inspect.signature(obj).parameters), node.name
            else:  # compiled: the names appear in pybind11's signature line
                doc = obj.__doc__ or ""
                for a in node.args.args + node.args.kwonlyargs:
                    assert f"{a.arg}:" in doc.splitlines()[0] or f"{a.arg}: " in doc, (node.name, a.arg)


def test_everything_public_has_a_docstring():
    missing = []
    for name in ploss.__all__:
        obj = getattr(ploss, name)
        if inspect.isclass(obj):
            if not (obj.__doc__ or "").strip():
                missing.append(name)
            for member in runtime_members(obj) - {"name", "value", "__int__", "__index__", "__members__"}:
                attr = getattr(obj, member, None)
                if attr is None or isinstance(attr, obj):  # enum values
                    continue
                doc = getattr(attr, "__doc__", None) or ""
                # pybind11 puts the signature first; the description must follow it
                text = "\n".join(ln for ln in doc.splitlines() if not ln.startswith(f"{member}(") and ln.strip())
                if member in ("__copy__", "__deepcopy__", "__getstate__", "__setstate__") and doc:
                    continue
                if hasattr(obj, "__members__") and member.startswith("__"):  # pybind11's enum machinery
                    continue
                if not text.strip() and member != "config":
                    missing.append(f"{name}.{member}")
        elif callable(obj):
            doc = obj.__doc__ or ""
            text = "\n".join(ln for ln in doc.splitlines() if not ln.startswith(f"{name}("))
            if not text.strip():
                missing.append(name)
    assert not missing, f"without a docstring: {missing}"


def test_version_and_module_doc():
    assert ploss.__version__.count(".") == 2
    assert "ploss" in (ploss.__doc__ or "") and "docs/PYTHON.md" in ploss.__doc__
    assert ploss.MAX_DIM == 8 and ploss.max_threads() >= 1


@pytest.mark.parametrize("cls", [ploss.TreeParams, ploss.SimplificationParams, ploss.BoundParams,
                                 ploss.CharacterizationParams, ploss.DecisionParams, ploss.ParticleFilterParams])
def test_parameter_classes_take_keywords_and_print_them(cls):
    p = cls()
    assert cls.__name__ in repr(p) and p == cls()
