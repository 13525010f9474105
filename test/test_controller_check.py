"""What the SIL says of a foreign controller's endpoints (ship_sil.run.controller_check)."""

from ship_sil.run.controller_check import diagnose, found_controller


def ep(topic, kind, node='ctl', ns='/ship', rel='reliable', dur='volatile', hist='unknown',
       depth=0):
    return {'topic': topic, 'kind': kind, 'node': node, 'namespace': ns, 'reliability': rel,
            'durability': dur, 'history': hist, 'depth': depth}


#: The SIL's own endpoints in a run with a foreign controller.
SIL = [ep('/ship/odom', 'publisher', 'plant'), ep('/ship/odom', 'subscription', 'recorder'),
       ep('/ship/reference', 'publisher', 'planner'),
       ep('/ship/cmd_wrench', 'subscription', 'plant'),
       ep('/ship/cmd_wrench', 'subscription', 'recorder')]
GOOD = [ep('/ship/odom', 'subscription'), ep('/ship/reference', 'subscription'),
        ep('/ship/cmd_wrench', 'publisher')]
SERVICES = {'/ship/ctl': ['/ship/ctl/get_parameters', '/ship/ctl/set_parameters']}


def check(endpoints, services=SERVICES):
    return diagnose({'endpoints': SIL + endpoints, 'services': services}, '/ship')


def test_a_good_controller_has_nothing_said_of_it():
    assert check(GOOD) == []
    assert found_controller({'endpoints': SIL + GOOD}, '/ship')
    assert not found_controller({'endpoints': SIL}, '/ship')  # the SIL's own nodes only


def test_no_controller_and_one_in_another_namespace():
    assert check([]) == ['no controller on /ship/odom, /ship/reference, /ship/cmd_wrench yet '
                         '(namespace /ship searched; no node has topics of those names '
                         'elsewhere)']
    moved = [dict(e, topic=e['topic'].replace('/ship', ''), namespace='/') for e in GOOD]
    (line,) = check(moved)
    assert '/ctl has /cmd_wrench, /odom, /reference instead' in line
    assert '-r __ns:={namespace}' in line


def test_wrong_qos_and_missing_endpoints_are_named_with_the_fix():
    lines = check([ep('/ship/odom', 'subscription', rel='best_effort'),
                   ep('/ship/reference', 'subscription', dur='transient_local',
                      hist='keep_last', depth=10),
                   ep('/ship/cmd_wrench', 'publisher', rel='best_effort')])
    assert any('subscription on /ship/odom is BEST_EFFORT: it may lose a sample' in ln
               for ln in lines)
    assert any('publisher on /ship/cmd_wrench is BEST_EFFORT: the plant and the recorder '
               'subscribe RELIABLE and never match it; make it RELIABLE' in ln for ln in lines)
    assert any('subscription to /ship/reference asks TRANSIENT_LOCAL' in ln for ln in lines)
    assert any('keeps the last 10 only' in ln for ln in lines)  # where a depth is known
    (line,) = check(GOOD[:2])
    assert line == '/ship/ctl never publishes /ship/cmd_wrench: the controller must subscribe ' \
        'odom and reference and publish cmd_wrench'


def test_a_node_without_parameter_services_is_named():
    (line,) = check(GOOD, {'/ship/ctl': ['/ship/ctl/get_type_description']})
    assert line.startswith('/ship/ctl has no /ship/ctl/get_parameters service')
