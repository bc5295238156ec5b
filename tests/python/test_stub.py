"""The type stub (python/facetrack/__init__.pyi, which editors complete from) names exactly what
the module has: the same public names, and in each class the same public members."""

import ast
import pathlib
import unittest

import facetrack

STUB = pathlib.Path(facetrack.__file__).with_name("__init__.pyi")


def stub_names():
    """{top-level public name: set of its public members (classes) or None}."""
    tree = ast.parse(STUB.read_text())
    names = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign):
                    members.add(item.target.id)
                elif isinstance(item, ast.Assign):
                    members.update(t.id for t in item.targets)
            names[node.name] = {m for m in members if not m.startswith("_")}
        elif isinstance(node, ast.FunctionDef):
            names[node.name] = None
        elif isinstance(node, ast.AnnAssign):
            names[node.target.id] = None
    return {name: members for name, members in names.items() if not name.startswith("_") or name == "__version__"}


def runtime_members(cls):
    members = {name for name in vars(cls) if not name.startswith("_")}
    if hasattr(cls, "__members__"):  # a pybind11 enum: name and value come with enum.Enum in the stub
        members -= {"name", "value"}
    return members


class StubMatchesModule(unittest.TestCase):
    def test_the_stub_is_in_the_package(self):
        self.assertTrue(STUB.is_file(), STUB)
        self.assertTrue(STUB.with_name("py.typed").is_file())

    def test_same_public_names(self):
        self.assertEqual(set(stub_names()), set(facetrack.__all__) | {"__version__"})

    def test_same_members_in_each_class(self):
        for name, members in stub_names().items():
            if members is None:
                continue
            with self.subTest(name=name):
                self.assertEqual(members, runtime_members(getattr(facetrack, name)))


if __name__ == "__main__":
    unittest.main()
