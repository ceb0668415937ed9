<root BTCPP_format="4" main_tree_to_execute="Main">
  <include path="include_cycle.xml"/>
  <BehaviorTree ID="Main">
    <AlwaysSuccess/>
  </BehaviorTree>
</root>
<!-- expect 2: include cycle: -->
