<root BTCPP_format="4" main_tree_to_execute="Mian">
  <BehaviorTree ID="Main">
    <AlwaysSuccess/>
  </BehaviorTree>
</root>
<!-- expect 1: main_tree_to_execute="Mian" names no BehaviorTree (defined: Main) -->
