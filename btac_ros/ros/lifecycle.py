"""A managed (lifecycle) node whose transitions call a node shell's methods.

``managed_node(name)`` makes an ``rclpy.lifecycle.LifecycleNode`` with the standard
services (``~/change_state``, ``~/get_state``, ...); its ``shell`` (set after) has
``configure``, ``activate``, ``deactivate``, ``cleanup`` and ``shutdown``, each returning
True on success. :func:`autostart` takes it through configure and activate.
"""


TRANSITIONS = ('configure', 'activate', 'deactivate', 'cleanup', 'shutdown')


def managed_node(name):
    """Return a LifecycleNode ``name`` whose transitions call ``node.shell``'s methods."""
    from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

    def result(ok):
        return TransitionCallbackReturn.SUCCESS if ok else TransitionCallbackReturn.FAILURE

    class ManagedNode(LifecycleNode):
        shell = None

    def transition(method):
        return lambda self, state: result(getattr(self.shell, method)())

    for method in TRANSITIONS:
        setattr(ManagedNode, f'on_{method}', transition(method))
    ManagedNode.on_error = transition('shutdown')  # an error in a transition: let go
    return ManagedNode(name)


def autostart(node, shell):
    """Configure then activate ``node`` for ``shell``; raise the shell's ``startup_error``."""
    node.shell = shell
    node.trigger_configure()
    if shell.startup_error is not None:
        shell.close()
        raise shell.startup_error
    node.trigger_activate()
