r"""Every command README.md and docs/*.md write in a shell block names real options.

Each fenced shell block is split into commands (``&&``, ``|``, ``;``, comments and ``\\``
continuations as the shell reads them). For a command of this package (``btac ...``, a node,
``ros2 run btac_ros NODE``, ``python benchmarks/...`` or ``python tools/...``) the venv's
executable runs with ``--help``, and every ``--option`` the document writes must be in that
help; for a node every ``-p NAME:=`` must be one of its parameters. A renamed flag fails here.
"""
import functools
import os
import pathlib
import re
import shlex
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = pathlib.Path(sys.executable).parent
NODES = ('learner', 'simulator', 'servo_driver', 'recorder', 'marker_tracker', 'gamepad',
         'viewer')
SHELL_LANGS = ('', 'sh', 'bash', 'shell', 'console')
WRAPPERS = ('sudo', 'env', 'time', 'exec')


def documents():
    return [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md'))]


def shell_lines(text):
    """Yield the logical lines of the fenced shell blocks of a Markdown text."""
    for match in re.finditer(r'^```(\w*)\n(.*?)^```', text, re.S | re.M):
        if match.group(1) in SHELL_LANGS:
            yield from match.group(2).replace('\\\n', ' ').splitlines()


def commands(line):
    """Return the commands of one shell line as token lists (usage brackets dropped)."""
    try:
        tokens = shlex.split(line.replace('[', ' ').replace(']', ' '), comments=True)
    except ValueError:
        return []
    out, current = [], []
    for token in tokens:
        if token in ('&&', '||', '|', ';'):
            out.append(current)
            current = []
        else:
            current.append(token)
    out.append(current)
    return [c for c in out if c]


def ours(tokens):
    """Return (executable argv, the rest) of a command of this package, or None."""
    while tokens and (tokens[0] in WRAPPERS or re.fullmatch(r'\w+=\S*', tokens[0])):
        tokens = tokens[1:]
    if not tokens:
        return None
    exe = tokens[0].removeprefix('.venv/bin/')
    if tokens[:3] == ['ros2', 'run', 'btac_ros'] and len(tokens) > 3:
        exe, tokens = tokens[3], tokens[3:]
    if exe == 'btac' or exe in NODES:
        subs = []
        for token in tokens[1:] if exe == 'btac' else ():
            if token.startswith('-'):
                break
            subs.append(token)
        return (str(BIN / exe), *subs), tokens[1 + len(subs):]
    if exe == 'python' and len(tokens) > 1 and re.match(r'(benchmarks|tools)/\w+\.py$',
                                                        tokens[1]):
        return (sys.executable, str(ROOT / tokens[1])), tokens[2:]
    return None


def documented():
    """Return [(document, argv, rest)] of every command of this package in the documents."""
    found = []
    for doc in documents():
        for line in shell_lines(doc.read_text()):
            for tokens in commands(line):
                hit = ours(tokens)
                if hit is not None:
                    found.append((doc.name, *hit))
    return found


@functools.lru_cache(maxsize=None)
def help_text(argv):
    env = dict(os.environ, COLUMNS='200')
    run = subprocess.run([*argv, '--help'], capture_output=True, text=True, timeout=120,
                         env=env, cwd=ROOT)
    assert run.returncode == 0, f'{" ".join(argv)} --help failed:\n{run.stderr}'
    return run.stdout


def test_the_documents_name_commands_of_every_kind():
    names = {pathlib.Path(argv[0]).name for _, argv, _ in documented()}
    assert {'btac', 'learner', 'servo_driver', 'simulator'} <= names, names
    assert len(documented()) > 30


@pytest.mark.parametrize('doc', [d.name for d in documents()])
def test_every_documented_option_exists(doc):
    problems = []
    for name, argv, rest in documented():
        if name != doc:
            continue
        text = help_text(argv)
        node = pathlib.Path(argv[0]).name in NODES
        ros = rest.index('--ros-args') if '--ros-args' in rest else len(rest)
        for token in rest[:ros]:
            if token.startswith('--'):
                option = token.split('=', 1)[0]
                if not re.search(rf'(?<![\w-]){re.escape(option)}(?![\w-])', text):
                    problems.append(f'{" ".join(rest)}: {option} is not an option of '
                                    f'{pathlib.Path(argv[-1]).name}')
        for flag, value in zip(rest[ros:], rest[ros + 1:]):
            if node and flag in ('-p', '--param'):
                param = value.split(':=', 1)[0]
                if not re.search(rf'^ [ *]{re.escape(param)} ', text, re.M) \
                        and param != 'use_sim_time':
                    problems.append(f'-p {value}: {param} is not a parameter of '
                                    f'{pathlib.Path(argv[0]).name}')
    assert not problems, '\n'.join(problems)
