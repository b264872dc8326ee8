"""A managed (lifecycle) node whose transitions call a node shell's methods.

``managed_node(name)`` makes an ``rclpy.lifecycle.LifecycleNode`` with the standard
services (``~/change_state``, ``~/get_state``, ...); its ``shell`` (set after) has
``configure``, ``activate``, ``deactivate``, ``cleanup`` and ``shutdown``, each returning
True on success. :func:`autostart` takes it through configure and activate.
"""


def managed_node(name):
    """Return a LifecycleNode ``name`` whose transitions call ``node.shell``'s methods."""
    from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

    def result(ok):
        return TransitionCallbackReturn.SUCCESS if ok else TransitionCallbackReturn.FAILURE

    class ManagedNode(LifecycleNode):
        shell = None

        def on_configure(self, state):
            return result(self.shell.configure())

        def on_activate(self, state):
            return result(self.shell.activate())

        def on_deactivate(self, state):
            return result(self.shell.deactivate())

        def on_cleanup(self, state):
            return result(self.shell.cleanup())

        def on_shutdown(self, state):
            return result(self.shell.shutdown())

        def on_error(self, state):
            return result(self.shell.shutdown())

    return ManagedNode(name)


def autostart(node, shell):
    """Configure then activate ``node`` for ``shell``; raise the shell's ``startup_error``."""
    node.shell = shell
    node.trigger_configure()
    if shell.startup_error is not None:
        shell.close()
        raise shell.startup_error
    node.trigger_activate()
