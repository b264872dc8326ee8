"""The public API's type hints hold: mypy (from PyPI) checks the typed modules.

Every public function of those modules is annotated, and mypy passes on them.
"""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
# The public API: the agent factory, both Gymnasium envs and their spaces, the contract and
# the configs' builder (core.settings.from_values, param_table, check).
TYPED = ['btac_ros/core/agents.py', 'btac_ros/robots/envs.py', 'btac_ros/robots/spaces.py',
         'btac_ros/ros/gym_env.py', 'btac_ros/control/contract.py', 'btac_ros/core/settings.py']


def unannotated(path):
    """Yield 'name:line' of public functions and methods without full annotations."""
    tree = ast.parse(path.read_text(), str(path))
    for node in [tree, *(n for n in ast.walk(tree) if isinstance(n, ast.ClassDef)
                         and not n.name.startswith('_'))]:
        for f in (n for n in node.body if isinstance(n, ast.FunctionDef)):
            if f.name.startswith('_') and f.name != '__init__':
                continue
            args = [a for a in f.args.args + f.args.kwonlyargs if a.arg not in ('self', 'cls')]
            extra = [a for a in (f.args.vararg, f.args.kwarg) if a is not None]
            if f.returns is None or any(a.annotation is None for a in args + extra):
                yield f'{f.name}:{f.lineno}'


def test_every_public_function_of_the_typed_modules_is_annotated():
    missing = {p: list(unannotated(ROOT / p)) for p in TYPED}
    assert not any(missing.values()), {p: m for p, m in missing.items() if m}


def test_the_check_finds_a_missing_annotation(tmp_path):
    path = tmp_path / 'm.py'
    path.write_text('def f(x: int) -> int:\n    return x\n\n\ndef g(x):\n    return x\n')
    assert list(unannotated(path)) == ['g:5']


def test_mypy_passes_on_the_typed_modules(tmp_path):
    api = pytest.importorskip('mypy.api', reason="pip install '.[test]'")
    # Imported modules are skipped (taken as Any): these files are what is checked, and
    # numpy's stubs would cost the check ten times its time.
    out, err, status = api.run(['--ignore-missing-imports', '--follow-imports=skip',
                                '--disable-error-code=import-untyped',
                                '--check-untyped-defs', '--disallow-incomplete-defs',
                                '--cache-dir', str(tmp_path / 'cache'),
                                *(str(ROOT / p) for p in TYPED)])
    assert status == 0, out + err
