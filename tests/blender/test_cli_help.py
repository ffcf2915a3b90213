"""The command line's help, as a new user reads it: every command named in the README and the
manual, every option's help with its default."""
import argparse
import os

import pytest

from kimono_addon.blender import cli

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _commands():
    top = cli.parser()
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def test_there_are_commands_to_check():
    assert {"build", "evaluate", "simulate", "assemble"} <= set(_commands())


@pytest.mark.parametrize("page", ["README.md", "docs/cli.md"])
def test_every_command_is_named_where_users_look(page):
    text = open(os.path.join(REPO, page), encoding="utf-8").read()
    missing = [name for name in _commands() if f"`{name}" not in text and f" {name} " not in text]
    assert not missing, f"{page} does not name the commands {missing}"


def test_every_option_says_its_default():
    silent = []
    for name, command in _commands().items():
        formatter = command._get_formatter()
        for action in command._actions:
            if not action.option_strings or action.default in (None, False, [], argparse.SUPPRESS):
                continue
            if "default" not in formatter._get_help_string(action):
                silent.append(f"{name} {action.option_strings[0]}")
    assert not silent, f"options whose help gives no default: {silent}"
