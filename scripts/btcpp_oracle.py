#!/usr/bin/env python3
"""BehaviorTree.CPP itself (4.8.2, from the `behaviortreepy` 0.1.4 wheel) as the oracle of the
differential harness (tests/btcpp_parity.rs): ticks every case of a batch in one process.

Input (stdin): a JSON array of cases
    {"xml": "<root BTCPP_format=\"4\">…", "main": null, "ticks": 8,
     "actions": {"A1": ["RS", "F"]}, "conditions": {"C1": "SFS"}}
- An action is a stateful action. Each activation (from its first tick while idle until it
  returns SUCCESS or FAILURE or is halted) plays the next pattern of its list (the last pattern
  repeats); within a pattern, each tick returns the next letter (S, F or R; the last repeats).
- A condition returns the next letter of its pattern on every call (S or F; the last repeats).

Output (stdout): a JSON array, one entry per case: {"ticks": [[event, …], …]} with one list per
tick of the events in order — "A1:R" (a leaf returned), "A1:halt" (a running action was halted),
"root:S" (the tree's status), then the root blackboard's entries as BT.CPP prints them, sorted
("bb:n=3", "bb:r=0.500000"; "bb:k=<empty>" for an entry without a readable value) — or
{"error": "…"} when BT.CPP refuses the tree, "endless_tick": N when tick N did not end (its
events are left out), and "tick_error": "…" when a tick threw (a script's run-time error; the
ticks before it are given).

A case with "period_msec": P is ticked on the wall clock, one tick every P ms (for Sleep, Delay
and Timeout, tests/btcpp_wall_clock.rs): the answer has "times_msec", when each tick began
(milliseconds since the first), and a tick's events include what BT.CPP's timer threads did
since the tick before (a Timeout halting its child).
"""

import time

import json
import os
import re
import sys

import behaviortreepy as bt

# More leaf events than this in one tick mean BT.CPP's tickOnce keeps waking itself up (a
# reactive node that restarts a yielding child on every wake-up): from then on every leaf fails
# at once, which ends the tick, and the case reports the tick as endless.
MAX_EVENTS_PER_TICK = 10_000

STATUS = {"S": bt.NodeStatus.SUCCESS, "F": bt.NodeStatus.FAILURE, "R": bt.NodeStatus.RUNNING}
LETTER = {bt.NodeStatus.SUCCESS: "S", bt.NodeStatus.FAILURE: "F", bt.NodeStatus.RUNNING: "R",
          bt.NodeStatus.IDLE: "I", bt.NodeStatus.SKIPPED: "K"}


# What a leaf answers once a tick passed MAX_EVENTS_PER_TICK: IDLE, which BT.CPP refuses with an
# exception that unwinds the tick (failing leaves do not end every endless loop: two reactive
# retries can restart each other forever, and Python exceptions in callbacks do not unwind).
ENDLESS = bt.NodeStatus.IDLE


class Log(list):
    """The events of the current tick; `overflowed` once it passed MAX_EVENTS_PER_TICK."""

    overflowed = False

    def add(self, event):
        if len(self) >= MAX_EVENTS_PER_TICK:
            self.overflowed = True
        else:
            self.append(event)


class Action:
    """A scripted stateful action: the activation's pattern, step by step."""

    def __init__(self, name, patterns, log):
        self.name, self.patterns, self.log = name, patterns, log
        self.activation, self.step = 0, 0

    def letter(self):
        if self.log.overflowed:
            return ENDLESS
        pattern = self.patterns[min(self.activation, len(self.patterns) - 1)]
        letter = pattern[min(self.step, len(pattern) - 1)]
        self.step += 1
        if letter != "R":
            self.activation, self.step = self.activation + 1, 0
        self.log.add(f"{self.name}:{letter}")
        return STATUS[letter]

    def on_start(self, _node):
        self.step = 0
        return self.letter()

    def on_running(self, _node):
        return self.letter()

    def on_halted(self, _node):
        self.activation, self.step = self.activation + 1, 0
        self.log.add(f"{self.name}:halt")


class Condition:
    """A scripted condition: the next letter on every call."""

    def __init__(self, name, pattern, log):
        self.name, self.pattern, self.log, self.calls = name, pattern, log, 0

    def __call__(self, _node):
        if self.log.overflowed:
            return ENDLESS
        letter = self.pattern[min(self.calls, len(self.pattern) - 1)]
        self.calls += 1
        self.log.add(f"{self.name}:{letter}")
        return STATUS[letter]


# A start tag with its attributes (values may hold `>`, as TinyXML-2 allows), and one attribute.
START_TAG = re.compile(r"""<([\w:.-]+)((?:\s+[\w:.-]+\s*=\s*(?:"[^"]*"|'[^']*'))*)(\s*/?)>""")
ATTRIBUTE = re.compile(r"""\s+([\w:.-]+)\s*=\s*("[^"]*"|'[^']*')""")


def without_leaf_ports(xml, leaves):
    """The XML with the port attributes of the scripted leaves removed (their IDs, names and the
    `_…` script attributes kept): behaviortreepy registers leaves without ports, and BT.CPP
    refuses a port its node type does not declare. The scripted leaves read no ports, in BT.CPP
    as in Umbra. The text is edited in place (TinyXML-2 reads files strict XML parsers refuse)."""

    def strip(match):
        tag, attributes, end = match.group(1), match.group(2), match.group(3)
        pairs = ATTRIBUTE.findall(attributes)
        name = next((value[1:-1] for key, value in pairs if key == "ID"), None) if tag in ("Action", "Condition") else tag
        if name not in leaves:
            return match.group(0)
        kept = [f" {key}={value}" for key, value in pairs if key in ("ID", "name") or key.startswith("_")]
        return f"<{tag}{''.join(kept)}{end}>"

    return START_TAG.sub(strip, xml)


def board(tree):
    """The root blackboard's entries, sorted, as events."""
    blackboard = tree.root_blackboard()
    events = []
    for key in sorted(blackboard.get_keys()):
        try:
            events.append(f"bb:{key}={blackboard.get_string(key)}")
        except Exception:  # an entry without a value BT.CPP can print
            events.append(f"bb:{key}=<empty>")
    return events


def run(case):
    log = Log()
    factory = bt.BehaviorTreeFactory()
    for name, patterns in case["actions"].items():
        action = Action(name, patterns, log)
        factory.register_simple_stateful_action(name, action.on_start, action.on_running, action.on_halted)
    for name, pattern in case["conditions"].items():
        factory.register_simple_condition(name, Condition(name, pattern, log))
    xml = without_leaf_ports(case["xml"], set(case["actions"]) | set(case["conditions"]))
    try:
        if case.get("main"):  # a document of several trees that names none: createTree(main)
            factory.register_behavior_tree_from_text(xml)
            tree = factory.create_tree(case["main"])
        else:
            tree = factory.create_tree_from_text(xml)
    except Exception as error:  # BT.CPP's RuntimeError for a tree it refuses
        return {"error": str(error)}
    ticks, times = [], []
    period = case.get("period_msec")
    started = time.monotonic()
    for tick in range(case["ticks"]):
        if period:
            time.sleep(max(0.0, started + tick * period / 1000 - time.monotonic()))
            times.append(int((time.monotonic() - started) * 1000))
        else:
            log.clear()
        try:
            status = tree.tick_once()
        except Exception as error:  # a leaf that answered IDLE, or a script's run-time error
            if not log.overflowed:
                return {"ticks": ticks, "tick_error": f"tick {tick + 1}: {error}"}
        if log.overflowed:
            return {"ticks": ticks, "endless_tick": tick + 1}
        ticks.append(log[:] + [f"root:{LETTER[status]}"] + board(tree))
        log.clear()
    tree.halt_tree()
    return {"ticks": ticks, "times_msec": times} if period else {"ticks": ticks}


def main():
    # BT.CPP prints its warnings to stdout: the answer goes to the original stdout, and
    # everything else to stderr.
    answer = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    cases = json.load(sys.stdin)
    json.dump([run(case) for case in cases], answer)
    answer.flush()


if __name__ == "__main__":
    main()
