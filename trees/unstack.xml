<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's secure-grasping policy with learned perception: GrRN finds the objects and who rests on
     whom, CSL-YOLO the grasp rectangles. Recoveries: another grasp, then another uncovered object; a
     failed verification re-perceives; at most 24 rounds, then FAILURE. Needs the shipped weights. -->
<root BTCPP_format="4" main_tree_to_execute="Unstack">
  <include path="pick.xml"/>

  <BehaviorTree ID="Unstack">
    <!-- Each round perceives once and removes at most one object; the pile is cleared when a round
         finds nothing. At most 24 rounds: then give up with FAILURE. -->
    <RetryUntilSuccessful num_attempts="24">
      <Sequence name="Round">
        <Perceive frame="{frame}"/>
        <DetectStack source="grrn" frame="{frame}" graph="{graph}"/>
        <Fallback>
          <IsPileCleared graph="{graph}"/>
          <Sequence name="PickOne">
            <DetectGrasps source="csl_yolo" frame="{frame}" grasps="{grasps}"/>
            <Fallback>
              <Sequence>
                <SubTree ID="PlanSecurePick" _autoremap="true"/>
                <SubTree ID="ExecutePick" _autoremap="true"/>
                <Perceive name="PerceiveAfter" frame="{frame_after}"/>
                <DetectStack name="DetectAfter" source="grrn" frame="{frame_after}" graph="{graph_after}"/>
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
        <SelectTarget graph="{graph}" frame="{frame}" target="{target}" rule="power" cover_threshold="0.35"/>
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
