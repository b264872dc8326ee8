"""The live view's entity paths and timelines, once (docs/live_view.md)."""
from btac_ros.control.contract import REWARD as REWARD_TOPIC

MODEL = '/robot/model'            # the robot's URDF; joint transforms below it
REWARD = REWARD_TOPIC.absolute()  # named as the learner's reward topic: /learner/reward
TD_ERROR = '/learner/td_error'
VALUE = '/learner/value'
DISTANCE = '/learner/distance_cm'
CAMERA = '/camera/image'
STEP = 'step'                     # timeline: the learning step
WALL = 'wall_time'                # timeline: when a message arrived


def measured(joint: str) -> str:
    return f'/robot/joints/{joint}/measured'


def commanded(joint: str) -> str:
    return f'/robot/joints/{joint}/commanded'


def policy(joint: str) -> str:
    return f'/learner/policy/{joint}'


def joint_transform(joint: str) -> str:
    return f'{MODEL}/joint_transforms/{joint}'


def base_pose() -> str:
    return f'{MODEL}/base_pose'


def diagnostics(status_name: str) -> str:
    """Return the path of a node's diagnostics (a status named ``<node>: <where>``)."""
    node = status_name.split(':')[0].strip().strip('/').replace(' ', '_')
    return f'/diagnostics/{node or "node"}'
