<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <Inverter>
        <AlwaysSuccess/>
        <AlwaysFailure/>
      </Inverter>
      <AlwaysSuccess>
        <AlwaysFailure/>
      </AlwaysSuccess>
      <Fallback/>
      <IfThenElse>
        <AlwaysSuccess/>
      </IfThenElse>
    </Sequence>
  </BehaviorTree>
</root>
<!-- expect 4: Inverter needs exactly 1 child element, it has 2 -->
<!-- expect 8: AlwaysSuccess is an Action and cannot have child elements (it has 1) -->
<!-- expect 11: Fallback needs at least 1 child element, it has 0 -->
<!-- expect 12: IfThenElse needs 2 or 3 child elements, it has 1 -->
