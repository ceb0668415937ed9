<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <MakeThing thing="{t}"/>
      <SubTree ID="Use" thin="{t}" _autoremap="yes"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Use">
    <UseThing thing="{thing}" scale="{scale}"/>
  </BehaviorTree>
</root>
<!-- expect 5: _autoremap: expected a bool (true/false/1/0), got 'yes' -->
<!-- expect 5: SubTree "Use" has no port 'thin' (did you mean 'thing'?): its tree uses scale, thing -->
