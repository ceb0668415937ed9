<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <RetryUntilSuccessful>
      <Timeout>
        <AlwaysSuccess/>
      </Timeout>
    </RetryUntilSuccessful>
  </BehaviorTree>
</root>
<!-- expect 3: RetryUntilSuccessful is missing required port 'num_attempts' (int) -->
<!-- expect 4: Timeout is missing required port 'msec' (int) -->
