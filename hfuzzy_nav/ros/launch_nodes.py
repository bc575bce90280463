"""The launch files' one step from the graph's plan to launch_ros Nodes. The
Node class is passed in, so this module needs no launch_ros (absent here)
and the two launch files share it."""
from hfuzzy_nav.ros.graph import PACKAGE


def launch_nodes(node_class, launched):
    """launch_ros.actions.Node actions (made with `node_class`) for LaunchedNodes."""
    return [node_class(package=PACKAGE, executable=n.executable, name=n.name,
                       namespace=n.namespace, output='screen',
                       parameters=[*n.params_files, dict(n.parameters)],
                       remappings=list(n.remaps))
            for n in launched]
