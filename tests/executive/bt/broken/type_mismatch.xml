<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <MakeThing thing="{x}"/>
      <IsSet flag="{x}"/>
      <SubTree ID="Inner" flag="{x}"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Inner">
    <IsSet flag="{flag}"/>
  </BehaviorTree>
</root>
<!-- expect 5: IsSet port 'flag' uses entry 'x' of scope / as bool, but MakeThing port 'thing' -->
<!-- expect 10: IsSet port 'flag' uses entry 'x' of scope / as bool, but MakeThing port 'thing' -->
