<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="PickAndPlace" _umbra_meta="{&quot;source&quot;:&quot;thesis Fig 2.4: a simple BT for an industrial pick and place task&quot;}">
  <BehaviorTree ID="PickAndPlace" _description="Picks the cubes in the order red, green, blue and places each at its target; fails as soon as an action fails.">
    <Sequence name="pick and place">
      <pick name="pick(red)" args="red" _description="picks a cube with colour red from the black belt" _umbra_model="{&quot;pre&quot;:[&quot;(free)&quot;,&quot;(has red)&quot;],&quot;add&quot;:[&quot;(holding red)&quot;],&quot;del&quot;:[&quot;(free)&quot;,&quot;(has red)&quot;]}"/>
      <place name="place" _description="places the currently held cube at its target position" _umbra_model="{&quot;pre&quot;:[&quot;(holding red)&quot;],&quot;add&quot;:[&quot;(free)&quot;,&quot;(placed red)&quot;],&quot;del&quot;:[&quot;(holding red)&quot;]}"/>
      <pick name="pick(green)" args="green" _description="picks a cube with colour green from the black belt" _umbra_model="{&quot;pre&quot;:[&quot;(free)&quot;,&quot;(has green)&quot;],&quot;add&quot;:[&quot;(holding green)&quot;],&quot;del&quot;:[&quot;(free)&quot;,&quot;(has green)&quot;]}"/>
      <place name="place" _description="places the currently held cube at its target position" _umbra_model="{&quot;pre&quot;:[&quot;(holding green)&quot;],&quot;add&quot;:[&quot;(free)&quot;,&quot;(placed green)&quot;],&quot;del&quot;:[&quot;(holding green)&quot;]}"/>
      <pick name="pick(blue)" args="blue" _description="picks a cube with colour blue from the black belt" _umbra_model="{&quot;pre&quot;:[&quot;(free)&quot;,&quot;(has blue)&quot;],&quot;add&quot;:[&quot;(holding blue)&quot;],&quot;del&quot;:[&quot;(free)&quot;,&quot;(has blue)&quot;]}"/>
      <place name="place" _description="places the currently held cube at its target position" _umbra_model="{&quot;pre&quot;:[&quot;(holding blue)&quot;],&quot;add&quot;:[&quot;(free)&quot;,&quot;(placed blue)&quot;],&quot;del&quot;:[&quot;(holding blue)&quot;]}"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="pick" _umbra_generated="true"/>
    <Action ID="place" _umbra_generated="true"/>
  </TreeNodesModel>
</root>
