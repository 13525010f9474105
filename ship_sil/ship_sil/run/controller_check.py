"""What is wrong with a foreign controller's endpoints, from a snapshot of the ROS graph.

A controller of another project (run_sil.py --controller CMD) meets the SIL on three topics
of the run's namespace (docs/controller_interface.md): it subscribes ``odom`` and
``reference`` and publishes ``cmd_wrench``, with the QoS of the contract, and keeps its
standard parameter services (the start-up handshake calls ``get_parameters``). When a run
does not start, the plant's start-up gate only says how many readers it matched; this
module says why, from what the graph shows (:mod:`ship_sil.tools.graph_probe` takes the
snapshot in the run's ROS domain).

A snapshot is plain data: {'endpoints': [{'topic', 'kind' ('publisher' or 'subscription'),
'node', 'namespace', 'reliability', 'durability', 'history', 'depth'}], 'services':
{node's full name: [service names]}}, the QoS in lower case ('reliable', 'best_effort',
'volatile', 'transient_local', 'keep_last', 'keep_all').
"""

#: The SIL's own nodes in a run with a foreign controller (and the probe).
SIL_NODES = ('plant', 'planner', 'recorder', 'run_sil_graph_probe')
#: What the controller must have, per topic: the endpoint kind.
NEEDED = (('odom', 'subscription'), ('reference', 'subscription'), ('cmd_wrench', 'publisher'))
#: The least history depth of a KEEP_LAST subscription to reference (the planner runs up to
#: 50 samples ahead of the odometry).
REFERENCE_DEPTH = 100
#: What a controller that matched every topic and then stopped answering may have wrong that
#: the graph cannot show: DDS discovery carries reliability and durability, not the history
#: (another process's endpoints list it as unknown, depth 0).
STALL_HINT = ('it matched odom, reference and cmd_wrench and stopped answering: if its '
              f'subscription to reference is KEEP_LAST with a depth below {REFERENCE_DEPTH}, '
              'the references of the first samples are gone before their odometry comes (the '
              'planner runs up to 50 samples ahead; the ROS graph does not show a history '
              f'depth); use KEEP_ALL or a depth of at least {REFERENCE_DEPTH}')


def full_name(namespace: str, node: str) -> str:
    """Return a node's full name, e.g. /ship/plant."""
    return namespace.rstrip('/') + '/' + node


def _topic(namespace: str, name: str) -> str:
    return namespace.rstrip('/') + '/' + name


def foreign_endpoints(snapshot: dict, namespace: str) -> list:
    """Return the endpoints of nodes that are not the SIL's own nodes of this run."""
    own = {full_name(namespace, n) for n in SIL_NODES} | {'/' + SIL_NODES[-1]}
    return [e for e in snapshot.get('endpoints', [])
            if full_name(e['namespace'], e['node']) not in own]


def _who(e: dict) -> str:
    return full_name(e['namespace'], e['node'])


def found_controller(snapshot: dict, namespace: str) -> bool:
    """Tell whether a snapshot shows a foreign node on any of the controller's topics."""
    wanted = {_topic(namespace, t) for t, _ in NEEDED}
    return any(e['topic'] in wanted for e in foreign_endpoints(snapshot, namespace))


def diagnose(snapshot: dict, namespace: str, services: bool = True) -> list:
    """Return what is wrong, one line each with how to fix it ([] when nothing is seen wrong).

    services: also say when the controller has no get_parameters service (what the start-up
    handshake needs; a run that went to its end has had it answered, or needed none, and
    another process may list a node's endpoints before its services).
    """
    ours = foreign_endpoints(snapshot, namespace)
    wanted = {_topic(namespace, t): kind for t, kind in NEEDED}
    found = {t: [e for e in ours if e['topic'] == t and e['kind'] == k]
             for t, k in wanted.items()}
    problems = []
    if not any(found.values()):
        names = {t for t, _ in NEEDED}
        elsewhere = sorted({(_who(e), e['topic']) for e in ours
                            if e['topic'].rsplit('/', 1)[-1] in names
                            and e['topic'] not in wanted})
        if elsewhere:
            nodes = ', '.join(sorted({who for who, _ in elsewhere}))
            topics = ', '.join(sorted({t for _, t in elsewhere}))
            problems.append(
                f'no controller on {", ".join(wanted)} (namespace {namespace} searched); '
                f"{nodes} has {topics} instead: start it in the run's namespace (add "
                f'-r __ns:={{namespace}} to its command line)')
        else:
            problems.append(f'no controller on {", ".join(wanted)} yet (namespace {namespace} '
                            f'searched; no node has topics of those names elsewhere)')
        return problems
    missing = [f'{"subscribes" if k == "subscription" else "publishes"} {t}'
               for t, k in wanted.items() if not found[t]]
    if missing:
        nodes = sorted({_who(e) for es in found.values() for e in es})
        problems.append(f'{", ".join(nodes)} never {" nor ".join(missing)}: the controller '
                        f'must subscribe odom and reference and publish cmd_wrench')
    for topic, es in found.items():
        for e in es:
            who, what = _who(e), ('publisher' if e['kind'] == 'publisher' else 'subscription')
            if e['reliability'] == 'best_effort':
                why = ('the plant and the recorder subscribe RELIABLE and never match it'
                       if e['kind'] == 'publisher' else
                       'it may lose a sample, and in lockstep the plant then waits forever')
                problems.append(f'{who}: its {what} on {topic} is BEST_EFFORT: {why}; make '
                                f'it RELIABLE')
            if e['kind'] == 'subscription' and e['durability'] == 'transient_local':
                problems.append(f'{who}: its subscription to {topic} asks TRANSIENT_LOCAL '
                                f"durability, which the SIL's VOLATILE publisher cannot give "
                                f'(they never match); make it VOLATILE')
            if topic.endswith('/reference') and e['kind'] == 'subscription' and \
                    e['history'] == 'keep_last' and 0 < e['depth'] < REFERENCE_DEPTH:
                problems.append(f'{who}: its subscription to {topic} keeps the last '
                                f'{e["depth"]} only: the planner runs up to 50 samples ahead, '
                                f'so references can be dropped before they are used; use '
                                f'KEEP_ALL or a depth of at least {REFERENCE_DEPTH}')
    services = snapshot.get('services', {}) if services else {}
    for who in sorted({_who(e) for es in found.values() for e in es}):
        if who in services and who + '/get_parameters' not in services[who]:
            problems.append(f'{who} has no {who}/get_parameters service: the start-up '
                            f"handshake calls it; keep the node's parameter services (do not "
                            f'create it with start_parameter_services=False)')
    return problems
