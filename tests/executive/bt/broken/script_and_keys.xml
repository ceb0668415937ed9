<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="x := 1"/>
      <UseThing thing="{two words}"/>
      <Action ID="Sleep" msec="5"/>
      <Condition ID="IsSet" flag="true"/>
      <Condition ID="AlwaysSuccess"/>
      <Sleep ID="Sleep" msec="1"/>
    </Sequence>
  </BehaviorTree>
</root>
<!-- expect 4: Script (BT.CPP's expression language) is not supported by this executive; use SetBlackboard -->
<!-- expect 5: UseThing port 'thing': malformed blackboard key '{two words}' -->
<!-- expect 8: AlwaysSuccess is an Action, not a Condition -->
<!-- expect 9: attribute ID is not allowed on <Sleep> -->
