<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <MakeThing thing="thing" count="{n}"/>
      <SetBlackboard value="1" output_key="{n}"/>
    </Sequence>
  </BehaviorTree>
</root>
<!-- expect 4: MakeThing port 'thing' is an output port: bind it to a blackboard entry like {thing}, not the literal 'thing' -->
<!-- expect 5: SetBlackboard: output_key names the entry itself: write output_key="n", not "{n}" -->
