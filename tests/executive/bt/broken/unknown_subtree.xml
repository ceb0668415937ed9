<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <SubTree ID="Pik"/>
      <Pick/>
      <SubTree/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Pick">
    <AlwaysSuccess/>
  </BehaviorTree>
</root>
<!-- expect 4: SubTree ID "Pik" names no BehaviorTree (did you mean 'Pick'?) (defined: Main, Pick) -->
<!-- expect 5: unknown node ID 'Pick': it is a BehaviorTree, place it with <SubTree ID="Pick"/> -->
<!-- expect 6: <SubTree> needs an ID attribute naming a BehaviorTree -->
