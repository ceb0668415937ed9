<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <AlwaysSuccess/>
    </Sequense>
  </BehaviorTree>
</root>
<!-- expect 5: malformed XML: mismatched tag -->
