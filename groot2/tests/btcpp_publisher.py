"""A BehaviorTree.CPP 4 process for the attach tests and the monitoring benchmark: publishes its
tree with Groot2Publisher on the port given, logs every transition with FileLogger2, and ticks
when told.

    btcpp_publisher.py PORT LOG [NODES [dense|sparse]]

Without NODES the tree is the tests' (SubTrees, a script, a Sleep); with NODES, a generated tree
of that many nodes: `dense` (the default), a Sequence of Fallback(AlwaysFailure,
Sequence(AlwaysSuccess × 6)) groups, in which every node changes status on every tick;
`sparse`, a Sequence of Sequence(AlwaysSuccess × 7, Sleep 20 ms) groups, in which a tick
reaches one group (the one whose Sleep runs).

stdin commands, one per line: `tick N MSEC` (tick N times, MSEC apart; prints `ticked`),
`quit`. Prints `ready` once the publisher is up."""
import sys
import time

import behaviortreepy as bt

XML = """<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence name="main">
      <Script code="count := count + 1; label := 'cycle'"/>
      <SubTree ID="Step" _autoremap="true"/>
      <SubTree ID="Step" name="again"/>
      <Fallback>
        <ScriptCondition code="count &gt; 1000"/>
        <AlwaysFailure name="give_up"/>
      </Fallback>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Step">
    <Sequence>
      <AlwaysSuccess name="step"/>
      <Sleep msec="20"/>
    </Sequence>
  </BehaviorTree>
</root>"""


def generated(nodes, shape):
    """A tree of exactly `nodes` nodes (at least 10): groups of 9, padded with AlwaysSuccess."""
    groups, rest = divmod(nodes - 1, 9)
    if shape == "sparse":
        group = "<Sequence>" + "<AlwaysSuccess/>" * 7 + '<Sleep msec="20"/></Sequence>'
    else:
        group = "<Fallback><AlwaysFailure/><Sequence>" + "<AlwaysSuccess/>" * 6 + "</Sequence></Fallback>"
    body = group * groups + "<AlwaysSuccess/>" * rest
    return f'<root BTCPP_format="4"><BehaviorTree ID="Main"><Sequence name="main">{body}</Sequence></BehaviorTree></root>'


def main():
    port, log_path = int(sys.argv[1]), sys.argv[2]
    factory = bt.BehaviorTreeFactory()
    factory.register_behavior_tree_from_text(generated(int(sys.argv[3]), sys.argv[4] if len(sys.argv) > 4 else "dense") if len(sys.argv) > 3 else XML)
    blackboard = bt.Blackboard.create()
    blackboard.set_int("count", 0)
    tree = factory.create_tree("Main", blackboard)
    publisher = bt.Groot2Publisher(tree, port)
    logger = bt.FileLogger(tree, log_path)
    print("ready", flush=True)
    for line in sys.stdin:
        words = line.split()
        if words[:1] == ["tick"]:
            count, msec = int(words[1]), float(words[2])
            # Ticks on a fixed schedule (MSEC apart from the first), not MSEC after each tick.
            start = time.monotonic()
            for index in range(count):
                tree.tick_once()
                time.sleep(max(0.0, start + (index + 1) * msec / 1000 - time.monotonic()))
            time.sleep(0.05)  # FileLogger2's writer thread flushes every 10 ms
            print("ticked", flush=True)
        elif words[:1] == ["quit"]:
            break
    del logger
    del publisher


main()
