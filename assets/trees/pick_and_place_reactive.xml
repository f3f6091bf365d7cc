<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="PickAndPlace" _umbra_meta="{&quot;source&quot;:&quot;thesis Fig 2.5: a BT that reacts to missing cubes in the pick and place task&quot;}">
  <BehaviorTree ID="PickAndPlace" _description="For each colour: if no cube of that colour is detected, the inverted condition succeeds and the next colour is handled; otherwise pick and place it.">
    <Sequence name="pick and place">
      <Fallback name="handle red">
        <Inverter>
          <FolCondition name="has(red)" formula="(has red)" _description="SUCCESS if a red cube is detected on the black belt"/>
        </Inverter>
        <Sequence>
          <pick name="pick(red)" args="red" _description="picks a cube with colour red from the black belt" _umbra_model="{&quot;pre&quot;:[&quot;(free)&quot;,&quot;(has red)&quot;],&quot;add&quot;:[&quot;(holding red)&quot;],&quot;del&quot;:[&quot;(free)&quot;,&quot;(has red)&quot;]}"/>
          <place name="place" _description="places the currently held cube at its target position" _umbra_model="{&quot;pre&quot;:[&quot;(holding red)&quot;],&quot;add&quot;:[&quot;(free)&quot;,&quot;(placed red)&quot;],&quot;del&quot;:[&quot;(holding red)&quot;]}"/>
        </Sequence>
      </Fallback>
      <Fallback name="handle green">
        <Inverter>
          <FolCondition name="has(green)" formula="(has green)" _description="SUCCESS if a green cube is detected on the black belt"/>
        </Inverter>
        <Sequence>
          <pick name="pick(green)" args="green" _description="picks a cube with colour green from the black belt" _umbra_model="{&quot;pre&quot;:[&quot;(free)&quot;,&quot;(has green)&quot;],&quot;add&quot;:[&quot;(holding green)&quot;],&quot;del&quot;:[&quot;(free)&quot;,&quot;(has green)&quot;]}"/>
          <place name="place" _description="places the currently held cube at its target position" _umbra_model="{&quot;pre&quot;:[&quot;(holding green)&quot;],&quot;add&quot;:[&quot;(free)&quot;,&quot;(placed green)&quot;],&quot;del&quot;:[&quot;(holding green)&quot;]}"/>
        </Sequence>
      </Fallback>
      <Fallback name="handle blue">
        <Inverter>
          <FolCondition name="has(blue)" formula="(has blue)" _description="SUCCESS if a blue cube is detected on the black belt"/>
        </Inverter>
        <Sequence>
          <pick name="pick(blue)" args="blue" _description="picks a cube with colour blue from the black belt" _umbra_model="{&quot;pre&quot;:[&quot;(free)&quot;,&quot;(has blue)&quot;],&quot;add&quot;:[&quot;(holding blue)&quot;],&quot;del&quot;:[&quot;(free)&quot;,&quot;(has blue)&quot;]}"/>
          <place name="place" _description="places the currently held cube at its target position" _umbra_model="{&quot;pre&quot;:[&quot;(holding blue)&quot;],&quot;add&quot;:[&quot;(free)&quot;,&quot;(placed blue)&quot;],&quot;del&quot;:[&quot;(holding blue)&quot;]}"/>
        </Sequence>
      </Fallback>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="FolCondition" _umbra_generated="true"/>
    <Action ID="pick" _umbra_generated="true"/>
    <Action ID="place" _umbra_generated="true"/>
  </TreeNodesModel>
</root>
