"""A BehaviorTree.CPP 4 process for the attach tests: publishes its tree with Groot2Publisher on
the port given, logs every transition with FileLogger2, and ticks when told.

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


def main():
    port, log_path = int(sys.argv[1]), sys.argv[2]
    factory = bt.BehaviorTreeFactory()
    factory.register_behavior_tree_from_text(XML)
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
            for _ in range(count):
                tree.tick_once()
                time.sleep(msec / 1000)
            time.sleep(0.05)  # FileLogger2's writer thread flushes every 10 ms
            print("ticked", flush=True)
        elif words[:1] == ["quit"]:
            break
    del logger
    del publisher


main()
