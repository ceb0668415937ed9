<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Repeat num_cycles="three">
      <Parallel success_count="1.5">
        <RunOnce then_skip="maybe">
          <UseThing thing="not-a-key" scale="0.5"/>
        </RunOnce>
        <AlwaysSuccess/>
      </Parallel>
    </Repeat>
  </BehaviorTree>
</root>
<!-- expect 3: Repeat: port 'num_cycles' (int): expected an integer, got 'three' -->
<!-- expect 4: Parallel: port 'success_count' (int): expected an integer, got '1.5' -->
<!-- expect 5: RunOnce: port 'then_skip' (bool): expected a bool (true/false/1/0), got 'maybe' -->
<!-- expect 6: UseThing: port 'thing' has type Thing, which has no literal form: bind it to a blackboard entry with {key}, not 'not-a-key' -->
