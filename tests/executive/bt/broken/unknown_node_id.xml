<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequense>
      <AlwaysSuccess/>
      <Perceiv/>
    </Sequense>
  </BehaviorTree>
</root>
<!-- expect 3: unknown node ID 'Sequense' (did you mean 'Sequence'?) -->
<!-- expect 5: unknown node ID 'Perceiv' -->
