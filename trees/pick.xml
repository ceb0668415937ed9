<?xml version="1.0" encoding="UTF-8"?>
<!-- Shared subtrees: executing a planned pick, and recovering to the observe pose after a failure. -->
<root BTCPP_format="4">
  <!-- Carry out a validated pick plan: pre-grasp, approach, close, lift, check the hand holds it,
       carry it to the drop zone, open, go back to the observe pose. -->
  <BehaviorTree ID="ExecutePick">
    <Sequence>
      <Release name="OpenHand"/>
      <ExecuteTrajectory name="ToPregrasp" plan="{plan}" segment="to_pregrasp" pick_target="{target}"/>
      <ExecuteTrajectory name="Approach" plan="{plan}" segment="approach" pick_target="{target}"/>
      <Grip force="20"/>
      <ExecuteTrajectory name="Lift" plan="{plan}" segment="lift" pick_target="{target}"/>
      <VerifyHeld/>
      <ExecuteTrajectory name="Transfer" plan="{plan}" segment="transfer" pick_target="{target}"/>
      <Release/>
      <ExecuteTrajectory name="Retreat" plan="{plan}" segment="retreat" pick_target="{target}"/>
    </Sequence>
  </BehaviorTree>

  <!-- After a failed pick: open the hand and go back to the observe pose, then report the failure. -->
  <BehaviorTree ID="RecoverToObserve">
    <Sequence>
      <Release name="DropWhateverIsHeld"/>
      <PlanToObserve plan="{recovery}"/>
      <ExecuteTrajectory name="BackToObserve" plan="{recovery}" segment="to_observe" pick_target="-1"/>
      <AlwaysFailure/>
    </Sequence>
  </BehaviorTree>
</root>
