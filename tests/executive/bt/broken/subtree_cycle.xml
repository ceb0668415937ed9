<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <SubTree ID="A"/>
  </BehaviorTree>
  <BehaviorTree ID="A">
    <Fallback>
      <SubTree ID="B"/>
    </Fallback>
  </BehaviorTree>
  <BehaviorTree ID="B">
    <Sequence>
      <AlwaysSuccess/>
      <SubTree ID="A"/>
    </Sequence>
  </BehaviorTree>
</root>
<!-- expect 13: SubTree cycle: A -> B -> A -->
