<root main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <AlwaysSuccess/>
    <AlwaysFailure/>
  </BehaviorTree>
  <BehaviorTree ID="Main">
    <AlwaysSuccess/>
  </BehaviorTree>
  <BehaviorTree ID="Sleep">
    <AlwaysSuccess/>
  </BehaviorTree>
  <Sequence/>
</root>
<!-- expect 1: <root> lacks BTCPP_format="4" -->
<!-- expect 2: BehaviorTree "Main" must have exactly one child element, it has 2 -->
<!-- expect 6: BehaviorTree "Main" is defined twice -->
<!-- expect 9: BehaviorTree ID "Sleep" is also the ID of a registered node -->
<!-- expect 12: unexpected <Sequence> under <root> -->
