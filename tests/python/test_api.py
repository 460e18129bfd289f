"""The public API: documented everywhere (test_stub.py checks the stub file against the module)."""
import inspect

import pytest

import ploss

# Special methods that are part of the API (and so must be in the stub when a class has them).
SPECIAL = {"__init__", "__call__", "__len__", "__copy__", "__deepcopy__", "__getstate__", "__setstate__", "__int__",
           "__index__"}
# What pybind11 adds to every enum class; the stub lists the values and name/value only.
ENUM_EXTRAS = {"__entries"}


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


def test_decision_params_compare_every_field():
    p = ploss.DecisionParams()
    for field, value in (("guarantee", "paper"), ("cost_aware", False), ("objective_histories", 7),
                         ("objective_replicates", 3), ("threads", 2)):
        q = p.copy()
        setattr(q, field, value)
        assert q != p and field + "=" in repr(q), field
