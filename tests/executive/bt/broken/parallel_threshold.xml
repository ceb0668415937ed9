<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Parallel success_count="3" failure_count="0">
      <AlwaysSuccess/>
      <AlwaysSuccess/>
    </Parallel>
  </BehaviorTree>
</root>
<!-- expect 3: Parallel: success_count=3 needs 3 children but the Parallel has 2 -->
<!-- expect 3: Parallel: failure_count=0 counts 0 children; use 1 or more -->
