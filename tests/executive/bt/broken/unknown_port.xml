<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <Sleep msec="10" mesc="3"/>
      <UseThing thing="{t}" scal="2"/>
      <AlwaysSuccess _skipIf="x == 1"/>
    </Sequence>
  </BehaviorTree>
</root>
<!-- expect 4: Sleep has no port 'mesc' (did you mean 'msec'?) (its ports: msec) -->
<!-- expect 5: UseThing has no port 'scal' (did you mean 'scale'?) (its ports: thing, scale, result) -->
<!-- expect 6: '_skipIf': BT.CPP scripted pre/post-conditions are not supported -->
