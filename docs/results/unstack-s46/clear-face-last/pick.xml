<?xml version="1.0" encoding="UTF-8"?>
<!-- Shared subtrees: executing a planned pick, and recovering to the observe pose after a failure. -->
<root BTCPP_format="4" main_tree_to_execute="ExecutePick">
  <!-- Carry out a validated pick plan: pre-grasp, approach, close, lift, check the hand holds it,
       carry it to the drop zone, check it is still in the hand (StillHeld: an object that slipped out on the
       way lies somewhere outside the camera's view, and the pick fails so the log says so), open, go back to
       the observe pose. The hand closes twice: first with a
       touch (0.3 N a finger, less than the friction that holds the lightest object where it lies), so the
       finger that arrives first stops on the object instead of pushing it across by the grasp's centring
       error into whatever rests or leans on it; then with the grip's 20 N, from both sides at once. -->
  <BehaviorTree ID="ExecutePick">
    <Sequence>
      <Release name="PreShape" opening="{opening}"/>
      <ExecuteTrajectory name="ToPregrasp" plan="{plan}" segment="to_pregrasp" pick_target="{target}"/>
      <ExecuteTrajectory name="Approach" plan="{plan}" segment="approach" pick_target="{target}"/>
      <Grip name="Touch" force="0.3"/>
      <Grip force="20"/>
      <ExecuteTrajectory name="Lift" plan="{plan}" segment="lift" pick_target="{target}"/>
      <VerifyHeld/>
      <ExecuteTrajectory name="Transfer" plan="{plan}" segment="transfer" pick_target="{target}"/>
      <VerifyHeld name="StillHeld"/>
      <Release/>
      <ExecuteTrajectory name="Retreat" plan="{plan}" segment="retreat" pick_target="{target}"/>
    </Sequence>
  </BehaviorTree>

  <!-- The same pick (touch, then grip) with a test lift: the camera looks after the grip, the hand rises only test_lift
       (PlanPick's probe_height), and the camera looks again. If anything outside the hand and the target rose with it, or sank
       as it rose (a neighbour leaning on its side), something rests or leans on the target that the perception missed: put it
       back down, let go, and fail (the caller
       recovers); the target is remembered in set_back, and SelectTarget leaves it until another object is
       removed. -->
  <BehaviorTree ID="ExecuteTestedPick">
    <Sequence>
      <Release name="PreShape" opening="{opening}"/>
      <ExecuteTrajectory name="ToPregrasp" plan="{plan}" segment="to_pregrasp" pick_target="{target}"/>
      <ExecuteTrajectory name="Approach" plan="{plan}" segment="approach" pick_target="{target}"/>
      <Grip name="Touch" force="0.3"/>
      <Grip force="20"/>
      <Perceive name="PerceiveGripped" frame="{frame_gripped}" mid_pick="true"/>
      <ExecuteTrajectory name="TestLift" plan="{plan}" segment="test_lift" pick_target="{target}"/>
      <Perceive name="PerceiveLifted" frame="{frame_lifted}" mid_pick="true"/>
      <Fallback name="LiftedAlone">
        <VerifyLiftedAlone before="{frame}" gripped="{frame_gripped}" lifted="{frame_lifted}" graph="{graph}" target="{target}"/>
        <Sequence name="SetBack">
          <ExecuteTrajectory name="SetDown" plan="{plan}" segment="set_down" pick_target="{target}"/>
          <Release name="LetGo" opening="{opening}"/>
          <AlwaysFailure/>
        </Sequence>
      </Fallback>
      <ExecuteTrajectory name="Lift" plan="{plan}" segment="lift" pick_target="{target}"/>
      <VerifyHeld/>
      <ExecuteTrajectory name="Transfer" plan="{plan}" segment="transfer" pick_target="{target}"/>
      <VerifyHeld name="StillHeld"/>
      <Release/>
      <ExecuteTrajectory name="Retreat" plan="{plan}" segment="retreat" pick_target="{target}"/>
    </Sequence>
  </BehaviorTree>

  <!-- After a failed pick: let go of whatever is held, the fingers no wider than the approach's pre-shape
       (no_wider: opening them fully down in the pile pushed neighbours over, after a grip that failed on
       pile 3,300,180), back the hand out of the pile along its approach (PlanToObserve's clear_height), go
       back to the observe pose, then report the failure. -->
  <BehaviorTree ID="RecoverToObserve">
    <Sequence>
      <Release name="DropWhateverIsHeld" no_wider="true"/>
      <PlanToObserve plan="{recovery}"/>
      <ExecuteTrajectory name="BackToObserve" plan="{recovery}" segment="to_observe" pick_target="-1"/>
      <AlwaysFailure/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="AnyDetected">
      <input_port name="graph" type="StackGraph">the latest scene</input_port>
      <input_port name="min_objects" type="int" default="1">this many detections count as something seen</input_port>
      <description>SUCCESS when the scene holds at least min_objects detections. With IsPileCleared after it in a Fallback, it tells 'nothing seen, and nothing there' from 'nothing seen, but the depth image shows something'.</description>
    </Condition>
    <Action ID="ComputeGraspPose">
      <input_port name="grasp" type="GraspRect">the chosen rectangle</input_port>
      <input_port name="frame" type="RGBDFrame">the frame with the depth image</input_port>
      <input_port name="graph" type="StackGraph" default="{graph}">detections and relations (optional)</input_port>
      <input_port name="target" type="int" default="{target}">index of the target object (optional)</input_port>
      <input_port name="support_threshold" type="float" default="0.5">P(target rests on j) above this: grasp shallow, so the pads close above what it rests on</input_port>
      <input_port name="widen" type="float" default="0.0">when the fingers would land on something, try openings up to this much wider (m)</input_port>
      <input_port name="turns" type="list[float]" default="">when the rectangle does not fit, try closing axes turned by these angles (°, in [-90, 90])</input_port>
      <input_port name="lean" type="float" default="0.0">where the surface at the centre is flat and leans 20° or more along the closing axis, come down its normal with the closing axis raised, up to this many degrees; 0: always straight down</input_port>
      <input_port name="shifts" type="list[float]" default="">when nothing fits at the centre, move it along the pads by these distances either way (m, in (0, 0.04]), staying on the top face, and search again</input_port>
      <input_port name="square" type="float" default="0.0">where the top face under the centre is a box's (a rectangle seen from above), turn a closing axis up to this many degrees off its sides square to them, so the pads close flat on two sides (°, in [0, 45]); 0: the rectangle's axis as it is</input_port>
      <input_port name="recentre" type="float" default="0.0">where the top face under the centre is an elongated box's and the rectangle closes across it more than this far from the face's middle along its length, try the centre moved onto the middle first (m, in [0, 0.05]); 0: the rectangle's centre as it is</input_port>
      <input_port name="defer_lean" type="bool" default="false">FAILURE instead of a leaning grasp (see lean), so that the tree can try the other candidates first and come back to this one in a later pass</input_port>
      <input_port name="clear_face" type="int" default="0">FAILURE when a patch of this many depth pixels stands more than 1 cm above the top face under the rectangle's centre, inside the face's footprint seen from above and in no other detection's box: something GrRN missed lies on the object, between the fingers (executive/on_face.py); 0: not checked</input_port>
      <input_port name="clear_face_except" type="list[str]" default="duck">targets of these labels are not checked by clear_face: their own top stands above the face under the rectangle (a duck's head over its back)</input_port>
      <output_port name="grasp_pose" type="Pose">end-effector pose at the grasp</output_port>
      <output_port name="opening" type="float" default="{opening}">finger opening for the approach (m)</output_port>
      <description>Rectangle + depth + intrinsics + camera pose → a top-down grasp pose in the base frame, with the opening and a depth that keeps the fingers above whatever lies under them and the palm and wrist above whatever stands under the hand (shallow when the graph says the target rests on another object); with widen &gt; 0 a rectangle too narrow for the object is widened until the pads clear it; with turns, when the rectangle still does not fit, closing axes turned by those angles about its centre are searched, each at the narrowest opening the depth image allows, skipping those askew to an elongated top face (the object would turn in the hand); with lean, a surface leaning along the closing axis is approached down its normal; with shifts, when nothing fits at the centre, the same search with the centre moved along the pads by those distances, on the same top face; with square, a closing axis a little off the sides of the box under the centre is first turned square to them; with recentre, a rectangle that closes across an elongated box (a book, a bar) more than that far from its middle is first tried moved along it to the middle; with clear_face &gt; 0, FAILURE when something stands on the top face under the rectangle's centre (a patch of that many pixels more than 1 cm above it, inside its footprint seen from above) where no other detection's box lies: GrRN missed it, and at the test lift the hand would hide it from the camera. FAILURE when no grasp fits.</description>
    </Action>
    <Action ID="DetectGrasps">
      <input_port name="frame" type="RGBDFrame">the frame to detect grasps in</input_port>
      <input_port name="source" type="str" default="csl_yolo">csl_yolo | ground_truth</input_port>
      <input_port name="weights" type="str" default="csl-yolo-twin.safetensors">CSL-YOLO weights file</input_port>
      <input_port name="conf_threshold" type="float" default="0.25">csl_yolo only: keep rectangles whose objectness is above this</input_port>
      <input_port name="flip_average" type="bool" default="false">csl_yolo only: average the network's outputs over the image and its three flips before the threshold and the NMS (four images in one forward pass)</input_port>
      <input_port name="uncovered_only" type="bool" default="false">ground_truth only: just the grasps on objects nothing rests on (a perfect secure-grasp detector: the oracle's upper bound)</input_port>
      <input_port name="leaning" type="float" default="0.0">ground_truth only: also rectangles across the faces of boxes leaning up to this many degrees (for ComputeGraspPose lean); 0: none</input_port>
      <input_port name="seeds" type="bool" default="false">ground_truth only: an object the label generator gives no grasp gets one seed rectangle on its mask, across its narrow direction, for ComputeGraspPose's search to make fit (twin.grasp_seeds)</input_port>
      <output_port name="grasps" type="GraspRects">list of GraspRect, best first</output_port>
      <description>Detect grasp rectangles (x, y, h, w, θ). source=csl_yolo runs CSL-YOLO on the colour image; source=ground_truth uses the twin's geometric grasps (oracle baseline, twin only).</description>
    </Action>
    <Action ID="DetectStack">
      <input_port name="frame" type="RGBDFrame">the frame to reason about</input_port>
      <input_port name="source" type="str" default="grrn">grrn | ground_truth</input_port>
      <input_port name="weights" type="str" default="grrn-twin-small.safetensors">GrRN weights file</input_port>
      <input_port name="score_threshold" type="float" default="0.5">keep detections scoring at least this</input_port>
      <input_port name="duplicate_iou" type="float" default="1.0">merge detections whose boxes overlap by more than this IoU into one object (1: never)</input_port>
      <input_port name="faint_threshold" type="float" default="0.0">also keep detections scoring at least this (below score_threshold) whose box overlaps a kept one's and stands more than faint_rise higher in the depth image: what may rest on it (0: off)</input_port>
      <input_port name="faint_rise" type="float" default="0.02">metres a faint detection's top must stand higher</input_port>
      <input_port name="own_top" type="bool" default="false">for faint_threshold, measure each object's top without the pixels inside smaller detections' boxes (SelectTarget's own_top)</input_port>
      <output_port name="graph" type="StackGraph">detections and adjacency probabilities</output_port>
      <description>Detect the objects and predict who rests on whom. source=grrn runs the GrRN network on the colour image; source=ground_truth reads the twin's exact scene (oracle baseline, twin only). With faint_threshold, fainter detections are kept too where they stand on a kept one (perception.faint_on_top): what the network barely sees on top of an object is what makes picking that object insecure.</description>
    </Action>
    <Action ID="ExecuteTrajectory">
      <input_port name="plan" type="PickPlan">the validated plan</input_port>
      <input_port name="segment" type="str">segment name: to_pregrasp, approach, lift, transfer, retreat, to_observe</input_port>
      <input_port name="pick_target" type="int" default="-1">the object being picked (for the safety log), -1 none</input_port>
      <description>Execute one segment of a plan. It is validated again against the arm's state right now (nothing moves on an unvalidated trajectory); RUNNING while the arm moves, SUCCESS at the end, FAILURE if rejected or late. Halting it stops the arm.</description>
    </Action>
    <Action ID="Grip">
      <input_port name="force" type="float" default="20.0">force limit per finger (N)</input_port>
      <description>Close the hand with a force limit; SUCCESS once the fingers have stopped (on an object or closed).</description>
    </Action>
    <Condition ID="IsPileCleared">
      <input_port name="graph" type="StackGraph">the latest scene</input_port>
      <input_port name="min_objects" type="int" default="1">fewer detections than this counts as cleared</input_port>
      <input_port name="frame" type="RGBDFrame" default="{frame}">the frame, for the depth check</input_port>
      <input_port name="region_min" type="list[float]" default="-0.3;-0.8">pile region corner x;y (m, base frame)</input_port>
      <input_port name="region_max" type="list[float]" default="0.3;-0.2">pile region corner x;y (m, base frame)</input_port>
      <input_port name="max_height" type="float" default="0.015">depth points higher than this are an object (m)</input_port>
      <input_port name="min_points" type="int" default="40">this many such points make an undetected object</input_port>
      <input_port name="ignore_empty" type="bool" default="false">detections whose box holds fewer than min_points depth points higher than max_height do not count (phantoms on the empty table; needs the frame)</input_port>
      <description>SUCCESS when fewer than min_objects objects are detected and, given a frame, the depth image shows nothing higher than max_height above the table inside the pile region (so a detector that misses objects cannot declare the pile cleared). With ignore_empty, a detection whose box holds fewer than min_points such depth points does not count: the detector's phantoms on the empty table (GrRN scores some patches of a bare table 0.3 under some lights), which no grasp can take.</description>
    </Condition>
    <Action ID="Perceive">
      <output_port name="frame" type="RGBDFrame">the new frame</output_port>
      <input_port name="mid_pick" type="bool" default="false">a frame during a pick (the test lift's): the pick goes on, and the frame is not the round's perception</input_port>
      <description>Capture an RGB-D frame (colour, depth in metres, intrinsics, camera pose in the base frame).</description>
    </Action>
    <Action ID="PlanPick">
      <input_port name="grasp_pose" type="Pose">end-effector pose at the grasp</input_port>
      <input_port name="opening" type="float" default="0.085">the gap the hand is pre-shaped to for the approach (m): the fingertips are checked against the table at it</input_port>
      <input_port name="pregrasp_height" type="float" default="0.1">pre-grasp distance above the grasp (m)</input_port>
      <input_port name="lift_height" type="float" default="0.15">lift after closing (m)</input_port>
      <input_port name="probe_height" type="float" default="0.0">test lift: the lift's first this-many metres as segment test_lift, with the branch set_down back to the grasp (for VerifyLiftedAlone); 0: none</input_port>
      <input_port name="shake_off" type="float" default="0.0">after the release, turn the open hand by this many degrees about its approach (the wrist roll) before the retreat, so an object hanging on a finger falls into the tray; 0: straight up</input_port>
      <input_port name="frame" type="RGBDFrame" default="{frame}">the frame the grasp comes from: its depth image gives the height the hand keeps on its way to the pre-grasp (optional)</input_port>
      <input_port name="transit_clearance" type="float" default="0.03">the pads stay this far above the highest point the depth image shows within 15 cm of the grasp until the hand is straight above the pre-grasp, then come straight down to it (m); 0: a plain joint move to the pre-grasp</input_port>
      <input_port name="carry_clearance" type="float" default="0.0">the lift rises at least this far above the highest point the depth image shows within 30 cm of the grasp (so the carried object, which stood at or above the table, clears the pile by as much), and the transfer keeps the lift's height until straight above the drop (m); 0: the plain lift and joint move to the drop</input_port>
      <output_port name="plan" type="PickPlan">the validated segments</output_port>
      <description>Plan the pick-and-place from the arm's current state: to_pregrasp, approach, lift (test_lift first, and the branch set_down, when probe_height &gt; 0), transfer to the drop zone, retreat (first turning the open hand by shake_off about its approach, when shake_off &gt; 0), and back to the observe pose (to_observe); each a validated Ruckig trajectory.</description>
    </Action>
    <Action ID="PlanToObserve">
      <input_port name="clear_height" type="float" default="0.2">back out of the pile along the approach until the end effector is this high (m, base frame) before the joint move; 0: straight back</input_port>
      <output_port name="plan" type="PickPlan">a plan with the single segment 'to_observe'</output_port>
      <description>Plan a validated way from the current state back to the observe pose (segment 'to_observe'). A hand lower than clear_height first backs out along its approach axis, the way it came down, to that height; only then does the joint move begin.</description>
    </Action>
    <Action ID="Release">
      <input_port name="opening" type="float" default="0.085">gap between the pads to open to (m); the full 0.085 by default</input_port>
      <input_port name="no_wider" type="bool" default="false">open no wider than the last Release opened it (an approach's pre-shape, the gap the grasp was checked to fit at): fingers opening wider down in the pile push the neighbours aside</input_port>
      <description>Open the hand, fully or to a given gap between the pads (the pre-shape before an approach, so the open fingers fit where the grasp was checked to fit); with no_wider, never wider than the last Release opened it (letting go inside a pile); SUCCESS once the fingers have stopped.</description>
    </Action>
    <Action ID="SelectGrasp">
      <input_port name="graph" type="StackGraph">detections</input_port>
      <input_port name="target" type="int">index of the target object</input_port>
      <input_port name="grasps" type="GraspRects">detected grasp rectangles</input_port>
      <input_port name="frame" type="RGBDFrame">the frame the rectangles come from</input_port>
      <input_port name="min_overlap" type="float" default="0.5">K(o, g) threshold</input_port>
      <input_port name="rank" type="str" default="centre">which rectangle first: centre (nearest the box centre) | score (best-scoring)</input_port>
      <input_port name="exclusive" type="bool" default="false">skip rectangles that lie as much inside a smaller detection's box (not a near-duplicate)</input_port>
      <input_port name="duplicate_iou" type="float" default="0.7">exclusive only: detections whose box overlaps the target's by more IoU are the same object</input_port>
      <output_port name="grasp" type="GraspRect">the chosen rectangle</output_port>
      <inout_port name="tried" type="any" default="{tried_grasps}">rectangles already tried on this frame</inout_port>
      <description>Choose the target's grasp: rectangles with K(o, g) = area(box ∩ g) / area(g) &gt; min_overlap belong to the object, the one nearest the box centre wins (rank=centre, the paper's rule) or the best-scoring one (rank=score). Skips rectangles already tried on this frame. With exclusive, a rectangle that lies as much (or more) inside a smaller detection's box is left to that object.</description>
    </Action>
    <Action ID="SelectRandom">
      <input_port name="graph" type="StackGraph">detections</input_port>
      <input_port name="frame" type="RGBDFrame">the frame the graph comes from</input_port>
      <input_port name="seed" type="int" default="0">random seed</input_port>
      <output_port name="target" type="int">index of the chosen object in graph.detections</output_port>
      <inout_port name="tried" type="any" default="{tried_targets}">objects already tried on this frame (kept by the node's caller)</inout_port>
      <output_port name="decision" type="any" default="{target_decision}">candidates and reasons</output_port>
      <description>Baseline: choose any detected object at random (seeded by the port and the frame time).</description>
    </Action>
    <Action ID="SelectTarget">
      <input_port name="graph" type="StackGraph">detections and adjacency probabilities</input_port>
      <input_port name="frame" type="RGBDFrame">the frame the graph comes from</input_port>
      <input_port name="edge_threshold" type="float" default="0.5">probability above which an edge exists</input_port>
      <input_port name="cover_threshold" type="float" default="0.5">max P(k→i) for object i to count as uncovered</input_port>
      <input_port name="rule" type="str" default="power">power | uncovered</input_port>
      <input_port name="prefer" type="str" default="score">tie-break among candidates: score | height (depth image)</input_port>
      <input_port name="rise" type="float" default="0.0">covered also when an overlapping detection's top is this much higher (m, depth; 0: off)</input_port>
      <input_port name="own_top" type="bool" default="false">with prefer=height, measure each object's top without the pixels inside smaller detections' boxes (what may stand on it)</input_port>
      <input_port name="min_score" type="float" default="0.0">never take an object detected below this score; it still covers the others (the faint detections DetectStack keeps on top of an object)</input_port>
      <input_port name="deadlock" type="str" default="fail">fail | highest: when every object counts as covered, FAILURE, or the highest object (needs prefer=height; for trees with a test lift, which sets it back if anything rises with it)</input_port>
      <input_port name="after_set_back" type="str" default="wait">wait | highest: when every object nothing rests on has been set back, FAILURE (wait for another to go), or the highest other object as deadlock=highest takes it (needs deadlock=highest)</input_port>
      <input_port name="after_no_plan" type="str" default="wait">wait | highest: when every object nothing rests on was tried on this frame (none of its grasps planned) or set back, FAILURE (the next round looks again), or the highest other object as deadlock=highest takes it (needs deadlock=highest; for a last pass after the grasp search)</input_port>
      <output_port name="target" type="int">index of the chosen object in graph.detections</output_port>
      <inout_port name="tried" type="any" default="{tried_targets}">objects already tried on this frame (kept by the node's caller)</inout_port>
      <output_port name="decision" type="any" default="{target_decision}">candidates, scores and reasons</output_port>
      <inout_port name="set_back" type="any" default="{set_back}">objects set back down after a test lift raised a neighbour: each {box, riser_uv}, the object's box and the centre of the patch that rose (None when unknown); cleared once a target has left the pile</inout_port>
      <description>Choose an object nothing rests on (paper §3.1): edges decided by P(i→j) &gt; edge_threshold and &gt; P(j→i); rule=power ranks the tops of the longest chains first (adjacency powers), rule=uncovered any uncovered object; an object is covered when any P(k→i) &gt; cover_threshold. Ties among candidates go to the higher detection score (prefer=score) or to the object whose top is highest in the depth image (prefer=height). With rise &gt; 0 (and prefer=height), an object under a detection that overlaps its box and stands more than rise higher in the depth image counts as covered too. Skips objects tried on this frame, and objects set back after a test lift (the detection that overlaps a set_back box most, by IoU &gt; 0.5, and its copies: detections overlapping that one by IoU &gt; 0.7); the detection under the centre of what rose at that test lift counts as resting on the set-back object, whatever the network says of the pair. With deadlock=highest, when every object counts as covered (the relations contradict each other: some object of a real pile has nothing on it), the highest object not tried or set back is taken, for trees whose picks start with a test lift; with after_set_back=highest as well, also when the only objects nothing rests on are set back (no other may go, and the scene stands still, so waiting changes nothing); with after_no_plan=highest, also when every object nothing rests on was tried on this frame (in the trees: none of its grasps planned) or set back, and at least one was tried (a last pass, after every grasp search: GrRN's relations likely hide what is free). Objects detected below min_score are never taken but still cover the others, except as that highest object. With own_top, an object's top leaves out the pixels inside smaller detections' boxes (what may stand on it).</description>
    </Action>
    <Action ID="SelectTopmost">
      <input_port name="graph" type="StackGraph">detections (the adjacency is ignored)</input_port>
      <input_port name="frame" type="RGBDFrame">the frame with the depth image</input_port>
      <output_port name="target" type="int">index of the chosen object in graph.detections</output_port>
      <inout_port name="tried" type="any" default="{tried_targets}">objects already tried on this frame (kept by the node's caller)</inout_port>
      <output_port name="decision" type="any" default="{target_decision}">candidates, heights and reasons</output_port>
      <inout_port name="set_back" type="any" default="{set_back}">objects set back down after a test lift raised a neighbour: each {box, riser_uv}, the object's box and the centre of the patch that rose (None when unknown); cleared once a target has left the pile</inout_port>
      <description>Baseline without GrRN's relations: choose the object whose top is highest, measured in the depth image. Skips objects tried on this frame and objects set back after a test lift.</description>
    </Action>
    <Condition ID="VerifyHeld">
      <description>SUCCESS when the fingers stopped short of closed: something is between them.</description>
    </Condition>
    <Condition ID="VerifyLiftedAlone">
      <input_port name="before" type="RGBDFrame" default="{frame}">the round's frame (the arm out of view)</input_port>
      <input_port name="gripped" type="RGBDFrame">the frame after the grip, before the test lift</input_port>
      <input_port name="lifted" type="RGBDFrame">the frame at the test lift</input_port>
      <input_port name="graph" type="StackGraph" default="{graph}">the scene the pick was planned on</input_port>
      <input_port name="target" type="int" default="{target}">the picked object's index in graph</input_port>
      <input_port name="grasp" type="GraspRect" default="{grasp}">the grasp rectangle picked: its centre finds the target's top face</input_port>
      <input_port name="min_rise" type="float" default="0.004">a pixel this much higher (m) has risen</input_port>
      <input_port name="max_rise" type="float" default="0.04">higher than this is the arm in front (m)</input_port>
      <input_port name="min_pixels" type="int" default="60">a patch of this many risen pixels is something lifted</input_port>
      <input_port name="margin_px" type="int" default="20">the target's box grown by this many pixels</input_port>
      <input_port name="min_sunk_pixels" type="int" default="300">a patch of this many pixels that sank by min_rise to max_rise, staying above the table, is a neighbour leaning on the target (0: not checked)</input_port>
      <inout_port name="set_back" type="any" default="{set_back}">objects set back down after a test lift raised a neighbour: each {box, riser_uv}, the object's box and the centre of the patch that rose (None when unknown); cleared once a target has left the pile</inout_port>
      <description>The test lift's check (executive/lift_check.py): compare the frame after the grip with the one at the test lift (PlanPick's test_lift) along the same camera rays, leaving out the arm (found against the round's frame), the hand, and the target: its top face, level or leaning (grown by margin_px), and whatever lies within 1 cm of that face seen from above (its detection box, grown by margin_px, only where no face is found: a box also holds what lies beside and under the target); what stands more than 1 cm above the face is compared even there and inside the hand's box, where the hand is not in front of it (something lying on the target, between the fingers). SUCCESS when no patch of min_pixels pixels rose by min_rise to max_rise: nothing rests or leans on the object, and the pads pinched nothing under it; and no patch of min_sunk_pixels pixels sank by as much, staying above the table (a neighbour leaning on the target's side, losing its support). Otherwise FAILURE, and the target's box is added to set_back, so that SelectTarget and SelectTopmost leave it until something else has been removed; when the patch that rose (or sank) lies outside the target's box, its centre goes with it, and SelectTarget takes the detection under that centre to rest on it. Needs a camera fixed in the base frame; the arm must be at the test lift.</description>
    </Condition>
    <Condition ID="VerifyRemoved">
      <input_port name="before" type="StackGraph">the scene the pick was planned on</input_port>
      <input_port name="target" type="int">the picked object's index in `before`</input_port>
      <input_port name="after" type="StackGraph">the scene after the pick</input_port>
      <input_port name="iou" type="float" default="0.3">box IoU that counts as the same place (loose: objects the target hid grow)</input_port>
      <inout_port name="set_back" type="any" default="{set_back}">objects set back down after a test lift raised a neighbour: each {box, riser_uv}, the object's box and the centre of the patch that rose (None when unknown); cleared once a target has left the pile</inout_port>
      <description>Compare the scene before and after the pick: SUCCESS when no detection of the new frame sits where the target was (box IoU ≤ iou) and every other object is still found where it was (IoU &gt; iou). Once the target has left its place (whether or not others moved) set_back is emptied: the pile changed, and what a test lift left may be free now.</description>
    </Condition>
  </TreeNodesModel>
</root>
