<root BTCPP_format="4">
  <BehaviorTree ID="First">
    <AlwaysSuccess/>
  </BehaviorTree>
  <BehaviorTree ID="Second">
    <AlwaysFailure/>
  </BehaviorTree>
</root>
<!-- expect 1: no main tree: the file defines 2 trees (First, Second); name one with main_tree_to_execute on <root> -->
