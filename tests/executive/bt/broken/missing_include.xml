<root BTCPP_format="4" main_tree_to_execute="Main">
  <include path="nowhere/pick.xml"/>
  <include/>
  <BehaviorTree ID="Main">
    <AlwaysSuccess/>
  </BehaviorTree>
</root>
<!-- expect 2: included file 'nowhere/pick.xml' not found -->
<!-- expect 3: <include> needs a path attribute -->
