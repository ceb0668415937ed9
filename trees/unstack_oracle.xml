<?xml version="1.0" encoding="UTF-8"?>
<!-- The upper bound: the paper's policy on the twin's exact scene (ground-truth objects, relations and
     grasps). Twin only. -->
<root BTCPP_format="4" main_tree_to_execute="Unstack">
  <include path="pick.xml"/>

  <BehaviorTree ID="Unstack">
    <!-- Each round perceives once and removes at most one object; the pile is cleared when a round
         finds nothing. At most 24 rounds: then give up with FAILURE. -->
    <RetryUntilSuccessful num_attempts="24">
      <Sequence name="Round">
        <Perceive frame="{frame}"/>
        <DetectStack source="ground_truth" frame="{frame}" graph="{graph}"/>
        <Fallback>
          <IsPileCleared graph="{graph}"/>
          <Sequence name="PickOne">
            <DetectGrasps source="ground_truth" frame="{frame}" grasps="{grasps}"/>
            <Fallback>
              <Sequence>
                <SubTree ID="PlanSecurePick" _autoremap="true"/>
                <SubTree ID="ExecutePick" _autoremap="true"/>
                <Perceive name="PerceiveAfter" frame="{frame_after}"/>
                <DetectStack name="DetectAfter" source="ground_truth" frame="{frame_after}" graph="{graph_after}"/>
                <VerifyRemoved before="{graph}" target="{target}" after="{graph_after}"/>
              </Sequence>
              <SubTree ID="RecoverToObserve" _autoremap="true"/>
            </Fallback>
            <AlwaysFailure name="NextRound"/>
          </Sequence>
        </Fallback>
      </Sequence>
    </RetryUntilSuccessful>
  </BehaviorTree>

  <!-- Try up to 3 uncovered objects, and up to 3 grasps on each, until one plans. -->
  <BehaviorTree ID="PlanSecurePick">
    <RetryUntilSuccessful name="NextTarget" num_attempts="3">
      <Sequence>
        <SelectTarget graph="{graph}" frame="{frame}" target="{target}" rule="power" cover_threshold="0.5"/>
        <RetryUntilSuccessful name="NextGrasp" num_attempts="3">
          <Sequence>
            <SelectGrasp graph="{graph}" target="{target}" grasps="{grasps}" frame="{frame}" grasp="{grasp}"/>
            <ComputeGraspPose grasp="{grasp}" frame="{frame}" grasp_pose="{grasp_pose}"/>
            <PlanPick grasp_pose="{grasp_pose}" opening="{opening}" plan="{plan}"/>
          </Sequence>
        </RetryUntilSuccessful>
      </Sequence>
    </RetryUntilSuccessful>
  </BehaviorTree>
</root>
